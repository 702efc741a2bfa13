// The fine calibration at scale: the normal-equation solver against Ceres
// with one residual block per sighting (the design it replaced), and the
// robust start on many sightings with a few per cent of false targets.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <set>

#include "../src/fine_problem.hpp"
#include "tcal/angle.hpp"
#include "tcal/fine.hpp"
#include "tcal/simulate.hpp"
#include "test_support.hpp"

using namespace tcal;
using namespace tcal::fine_detail;

namespace {

std::vector<Sighting> campaign(int n, const Calibration& truth, std::mt19937_64& rng) {
  std::vector<Sighting> s;
  s.reserve(n);
  for (int k = 0; k < n; ++k) {
    const TruePose pose{{test::uniform(rng, 0, 360), test::uniform(rng, -3, 3), test::uniform(rng, -3, 3)},
                        {test::uniform(rng, 0, 360), test::uniform(rng, -2, 60)}};
    s.push_back(simulate_sighting(truth, pose, NoiseModel{}, rng, std::to_string(k + 1)));
  }
  return s;
}

/// The whitened residual as the Ceres design had it: rotation (x, y, z, w)
/// and the IE term.
struct CeresCost {
  const Obs* o;
  template <typename T>
  bool operator()(const T* q, const T* ie, T* out) const {
    std::array<T, kMountTermCount> terms;
    terms.fill(T(0.0));
    terms[static_cast<int>(MountTerm::IE)] = ie[0];
    T r[2];
    residual_t(*o, o->u_i.cast<T>().eval(), q, terms.data(), r);
    out[0] = o->W(0, 0) * r[0] + o->W(0, 1) * r[1];
    out[1] = o->W(1, 0) * r[0] + o->W(1, 1) * r[1];
    return true;
  }
};

}  // namespace

TEST(FineScale, NormalEquationSolverMatchesCeresPerSightingBlocks) {
  std::mt19937_64 rng(test::kSeed + 71);
  Calibration truth;
  truth.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
  truth.mount[MountTerm::IE] = deg_to_rad(0.05);
  const auto s = campaign(3000, truth, rng);
  std::vector<Obs> obs = prepare(s, NoiseModel{});
  FreeSet fitted;
  fitted.terms[static_cast<int>(MountTerm::IE)] = true;
  Params p;
  update_whitening(obs, p, NoiseModel{}, NoiseScale{});
  const std::vector<bool> all(obs.size(), true);
  for (bool robust : {false, true}) {
    Params mine = p;
    Eigen::MatrixXd cov;
    const SolverStatus st = solve(obs, all, fitted, robust, mine, &cov);
    ASSERT_TRUE(st.converged) << st.message;

    // Ceres, tolerances far tighter than the fit's.
    Params ref = p;
    ceres::Problem problem;
    ceres::CauchyLoss cauchy(3.0);
    double ie = 0.0;
    for (const Obs& o : obs)
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<CeresCost, 2, 4, 1>(new CeresCost{&o}),
                               robust ? new ceres::CauchyLoss(3.0) : nullptr, ref.q.data(), &ie);
    problem.SetManifold(ref.q.data(), new ceres::EigenQuaternionManifold);
    ceres::Solver::Options so;
    so.linear_solver_type = ceres::DENSE_QR;
    so.function_tolerance = so.gradient_tolerance = so.parameter_tolerance = 1e-16;
    so.max_num_iterations = 200;
    ceres::Solver::Summary summary;
    ceres::Solve(so, &problem, &summary);
    ref.terms[static_cast<int>(MountTerm::IE)] = ie;
    const double angle = rad_to_deg(rotation_angle_between(mine.R(), ref.R()));
    EXPECT_LT(angle, 1e-9) << (robust ? "robust" : "plain");
    EXPECT_NEAR(rad_to_deg(mine.terms[static_cast<int>(MountTerm::IE)]), rad_to_deg(ie), 1e-9);

    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    co.null_space_rank = -1;
    ceres::Covariance covariance(co);
    const std::vector<const double*> blocks = {ref.q.data(), &ie};
    ASSERT_TRUE(covariance.Compute(blocks, &problem));
    Eigen::Matrix<double, 4, 4, Eigen::RowMajor> C;
    covariance.GetCovarianceMatrixInTangentSpace(blocks, C.data());
    ASSERT_EQ(cov.rows(), 4);
    for (int a = 0; a < 4; ++a)
      for (int b = 0; b < 4; ++b)
        EXPECT_NEAR(cov(a, b), C(a, b), 1e-7 * std::sqrt(C(a, a) * C(b, b))) << a << "," << b;
  }
}

TEST(FineScale, OnePercentFalseTargetsAmongManySightingsAreAllExcluded) {
  // 1 % of 40 000 rows point at a false target 0.5° away (25 σ): half in
  // one block of consecutive rows (a pseudo-target tracked for a while), half
  // scattered. Every one must be excluded and the rotation stay unbiased.
  std::mt19937_64 rng(test::kSeed + 72);
  Calibration truth;
  truth.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
  auto s = campaign(40000, truth, rng);
  std::set<std::size_t> planted;
  for (std::size_t k = 21000; k < 21200; ++k) planted.insert(k);
  std::uniform_int_distribution<std::size_t> pick(0, s.size() - 1);
  while (planted.size() < 400) planted.insert(pick(rng));
  for (std::size_t k : planted) s[k].target_n->az_deg += 0.5;
  FineOptions o;
  o.terms = TermSelection::none;
  const FineResult r = fine_calibrate(s, o);
  std::size_t missed = 0;
  for (std::size_t k : planted) missed += !r.residuals[k].outlier;
  EXPECT_EQ(missed, 0u);
  // The χ² cut (99.9 %) excludes ≈ 0.1 % of the good rows as well.
  EXPECT_LT(r.excluded, planted.size() + 120);
  const Eigen::Matrix3d C = r.rotation_covariance();
  const double sigma = std::sqrt(C.trace());
  EXPECT_LT(rotation_angle_between(r.calibration.T_i_t, truth.T_i_t), 5 * sigma);
}
