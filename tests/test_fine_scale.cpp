// The fine calibration at scale: the normal-equation solver against Ceres
// with one residual block per sighting (the design it replaced), and the
// robust start on many sightings with a few per cent of false targets.
#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <set>

#include "../src/fine_fit.hpp"
#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/simulate.hpp"
#include "test_support.hpp"

using namespace tcal;
using namespace tcal::fine_detail;

namespace {

/// A random T_i_t within 2° of identity and the index error `ie_deg`.
Calibration random_truth(std::mt19937_64& rng, double ie_deg) {
  Calibration truth;
  truth.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
  truth.mount[MountTerm::IE] = deg_to_rad(ie_deg);
  return truth;
}

std::vector<Sighting> campaign(int n, const Calibration& truth, std::mt19937_64& rng,
                               double el_lo_deg = -2, double el_hi_deg = 60) {
  std::vector<Sighting> s;
  s.reserve(n);
  for (int k = 0; k < n; ++k) {
    const TruePose pose{{test::uniform(rng, 0, 360), test::uniform(rng, -3, 3), test::uniform(rng, -3, 3)},
                        {test::uniform(rng, 0, 360), test::uniform(rng, el_lo_deg, el_hi_deg)}};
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
    const Eigen::Matrix2d W = o->W();
    out[0] = W(0, 0) * r[0] + W(0, 1) * r[1];
    out[1] = W(1, 0) * r[0] + W(1, 1) * r[1];
    return true;
  }
};

}  // namespace

TEST(FineScale, NormalEquationSolverMatchesCeresPerSightingBlocks) {
  std::mt19937_64 rng(test::kSeed + 71);
  const Calibration truth = random_truth(rng, 0.05);
  const auto s = campaign(3000, truth, rng);
  FineProblem prob(prepare(s, NoiseModel{}), NoiseModel{});
  const ObsList& obs = prob.sightings();
  FreeSet fitted;
  fitted.terms[static_cast<int>(MountTerm::IE)] = true;
  Params p;
  prob.whiten(p, NoiseScale{});
  const std::vector<bool> all(obs.size(), true);
  for (bool robust : {false, true}) {
    Params mine = p;
    Eigen::MatrixXd cov;
    const SolverStatus st = solve(prob, all, fitted, robust, mine, &cov);
    ASSERT_TRUE(st.converged()) << st.message;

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

TEST(FineScale, TheRotationUpdateIsCeresQuaternionManifoldPlus) {
  // plus() writes EigenQuaternionManifold::Plus out (and normalises): the
  // tangent δ is half the rotation angle, applied on the left.
  std::mt19937_64 rng(31);
  const ceres::EigenQuaternionManifold manifold;
  FreeSet fitted;
  for (int trial = 0; trial < 200; ++trial) {
    Params p;
    p.set_R(euler_to_matrix(test::random_euler(rng, 180.0)));
    Eigen::VectorXd delta(3);
    const double scale = trial % 2 ? 1e-6 : 0.5;
    for (int c = 0; c < 3; ++c) delta[c] = test::uniform(rng, -scale, scale);
    std::array<double, 4> ref{};
    ASSERT_TRUE(manifold.Plus(p.q.data(), delta.data(), ref.data()));
    const Params mine = plus(p, delta, fitted);
    for (int c = 0; c < 4; ++c) EXPECT_NEAR(mine.q[c], ref[c], 4e-16) << trial;
    // Twice δ is the rotation angle (kTangentToRotation).
    const Eigen::AngleAxisd turn(mine.R() * p.R().transpose());
    EXPECT_NEAR(turn.angle(), kTangentToRotation * delta.norm(), 1e-12);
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

TEST(FineScale, TermColumnsEqualJetsThroughTheWholeModel) {
  // residual_and_jacobian() writes the term columns out by the chain rule;
  // the reference differentiates residual_t() (the model in one expression)
  // with jets in every term, at random terms, fitted or fixed.
  std::mt19937_64 rng(test::kSeed + 73);
  const Calibration truth = random_truth(rng, 0.0);
  const auto s = campaign(200, truth, rng);
  const ObsList obs = prepare(s, NoiseModel{});
  using Jet = ceres::Jet<double, kMountTermCount>;
  for (int trial = 0; trial < 40; ++trial) {
    Params p;
    p.set_R(truth.T_i_t);
    // Some terms at zero, fitted or not (the score test's case), and in a
    // quarter of the trials CA and NPAE both at zero (their rotations skipped).
    for (double& t : p.terms)
      t = test::uniform(rng, 0, 1) < 0.3 ? 0.0 : deg_to_rad(test::uniform(rng, -0.5, 0.5));
    if (trial % 4 == 0)
      p.terms[static_cast<int>(MountTerm::CA)] = p.terms[static_cast<int>(MountTerm::NPAE)] = 0.0;
    FreeSet fitted;
    for (auto&& f : fitted.terms) f = test::uniform(rng, 0, 1) < 0.6;
    const auto free = free_parameters(fitted);
    for (std::size_t k = 0; k < obs.size(); k += 7) {
      const Obs& o = obs[k];
      if (std::abs(o.el) < deg_to_rad(6.0)) continue;  // TX's cot E
      Eigen::Vector2d r;
      JacobianRows J;
      residual_and_jacobian(o, p, p.R(), fitted, r, J);
      std::array<Jet, 4> q;
      for (int c = 0; c < 4; ++c) q[c] = Jet(p.q[c]);
      std::array<Jet, kMountTermCount> terms;
      for (int t = 0; t < kMountTermCount; ++t) terms[t] = Jet(p.terms[t], t);
      Jet ref[2];
      residual_t(o, o.u_i.cast<Jet>().eval(), q.data(), terms.data(), ref);
      int col = 3;
      for (int t = 0; t < kMountTermCount; ++t) {
        if (!fitted.terms[t]) continue;
        ASSERT_EQ(free[col].name, mount_term_name(static_cast<MountTerm>(t)));
        for (int row = 0; row < 2; ++row)
          EXPECT_NEAR(J(row, col), ref[row].v[t], 1e-12 * (1 + std::abs(ref[row].v[t])))
              << free[col].name << " row " << row;
        ++col;
      }
      EXPECT_EQ(col, J.cols());
      for (int row = 0; row < 2; ++row) EXPECT_NEAR(r[row], ref[row].a, 1e-15);
    }
  }
}

// The prepared sightings live in blocks of kObsBlock: indexing, iteration
// and the residual table that frees them must see every sighting once, in
// file order, across block edges.
TEST(FineScale, PreparedSightingsSpanBlocksAndTheResidualTableReleasesThem) {
  std::mt19937_64 rng(test::kSeed + 73);
  const Calibration truth = random_truth(rng, 0.0);
  const std::size_t n = 2 * kObsBlock + kObsBlock / 2 + 3;
  const auto s = campaign(static_cast<int>(n), truth, rng);
  FineProblem prob(prepare(s, NoiseModel{}), NoiseModel{});
  const ObsList& obs = prob.sightings();
  ASSERT_EQ(obs.size(), n);
  std::size_t seen = 0;
  for (const Obs& o : obs) {
    EXPECT_EQ(obs.id(seen), s[seen].id);
    EXPECT_EQ(o.line, s[seen].line);
    ++seen;
  }
  EXPECT_EQ(seen, n);
  for (std::size_t k : {kObsBlock - 1, kObsBlock, 2 * kObsBlock, n - 1})
    EXPECT_NEAR(obs[k].az, deg_to_rad(s[k].encoder->az_deg), 1e-15) << k;
  Fit f;
  f.p.set_R(truth.T_i_t);
  f.inlier.assign(n, true);
  f.inlier[kObsBlock] = false;
  prob.whiten(f.p, NoiseScale{});
  FineResult kept, released;
  fill_residuals(kept, prob, f);
  fill_residuals(released, prob, f, true);
  ASSERT_EQ(released.residuals.size(), n);
  for (std::size_t k = 0; k < n; ++k) {
    EXPECT_EQ(released.residuals[k].id, s[k].id);
    EXPECT_EQ(released.residuals[k].az_deg, kept.residuals[k].az_deg);
    EXPECT_EQ(released.residuals[k].normalized, kept.residuals[k].normalized);
  }
  EXPECT_EQ(released.excluded, 1u);
  EXPECT_TRUE(released.residuals[kObsBlock].outlier);
  EXPECT_EQ(released.chi2, kept.chi2);
}

// Sightings added one by one as a file is read give the calibration of the
// same sightings held in a vector, to the bit.
TEST(FineScale, SightingsAddedOneByOneGiveTheCalibrationOfTheVector) {
  std::mt19937_64 rng(test::kSeed + 79);
  const Calibration truth = random_truth(rng, 0.03);
  const auto s = campaign(3000, truth, rng);
  FineOptions opt;
  opt.terms = TermSelection::automatic;
  const FineResult a = fine_calibrate(s, opt);
  FineSightings in(opt);
  for (const Sighting& x : s) in.add(x);
  EXPECT_EQ(in.size(), s.size());
  const FineResult b = fine_calibrate(std::move(in));
  EXPECT_EQ((a.calibration.T_i_t - b.calibration.T_i_t).norm(), 0.0);
  EXPECT_EQ(a.calibration.mount.term_rad, b.calibration.mount.term_rad);
  const Eigen::AngleAxisd err(b.calibration.T_i_t * truth.T_i_t.transpose());
  EXPECT_LT(rad_to_deg(err.angle()), 5e-3);
  ASSERT_EQ(a.residuals.size(), b.residuals.size());
  EXPECT_EQ(a.residuals.back().id, b.residuals.back().id);
  EXPECT_EQ(a.chi2, b.chi2);

  FineSightings bad(opt);
  Sighting no_encoder = s.front();
  no_encoder.encoder.reset();
  EXPECT_THROW(bad.add(no_encoder), InputError);
}

// A sighting keeps the source of its direction only for what the fit can
// move, and a fit that moves a direction prepared without one says so
// rather than calling the block undetermined.
TEST(FineScale, DirectionSourcesAreKeptOnlyForWhatTheFitCanMove) {
  std::mt19937_64 rng(test::kSeed + 83);
  const Calibration truth = random_truth(rng, 0.0);
  auto s = campaign(50, truth, rng);
  for (auto& x : s) x.ins_rate_deg_s = Eigen::Vector3d(1.0, 0.2, -0.3);
  FineOptions opt;
  EXPECT_TRUE(movable(opt).latency);
  EXPECT_FALSE(movable(opt).lever_arm);
  opt.latency_s = 0.01;
  EXPECT_FALSE(movable(opt).latency);
  opt.estimate_lever_arm = true;
  EXPECT_TRUE(movable(opt).lever_arm);
  opt.method = FineMethod::svd;
  EXPECT_FALSE(movable(opt).lever_arm);

  const ObsList kept = prepare(s, NoiseModel{}, 0.0, Vec3::Zero(), Movable{true, false});
  const ObsList fixed = prepare(s, NoiseModel{}, 0.0, Vec3::Zero(), Movable{false, false});
  for (std::size_t k = 0; k < s.size(); ++k) {
    EXPECT_TRUE(kept[k].src) << k;
    EXPECT_FALSE(fixed[k].src) << k;
    EXPECT_EQ(kept[k].u_i, fixed[k].u_i) << k;  // the same direction either way
  }
  FreeSet fitted;
  fitted.latency = true;
  Params p;
  p.set_R(truth.T_i_t);
  Eigen::Vector2d r;
  JacobianRows J;
  EXPECT_NO_THROW(residual_and_jacobian(kept[0], p, p.R(), fitted, r, J));
  EXPECT_THROW(residual_and_jacobian(fixed[0], p, p.R(), fitted, r, J), std::logic_error);

  FineSightings in{FineOptions{}};
  for (const Sighting& x : s) in.add(x);
  (void)fine_calibrate(std::move(in));
  EXPECT_THROW(in.add(s.front()), std::logic_error);  // NOLINT(bugprone-use-after-move)
}

// The mount model in doubles (Obs::measured, measured_derivatives,
// measured_columns: the shifted angles' sines and cosines by angle addition,
// the bases by multiple angles) against the model itself by jets: the LOS,
// its encoder derivatives and every fitted term's column, for random terms
// and random fitted sets (terms fitted at 0 included, IE alone included),
// near the horizon and, for TX's cot E, away from it; the rotation columns
// by central differences over the manifold.
TEST(FineScale, TheMountModelInDoublesEqualsItsJets) {
  std::mt19937_64 rng(test::kSeed + 89);
  const Calibration truth = random_truth(rng, 0.0);
  using JetT = ceres::Jet<double, kMountTermCount>;
  using Jet2 = ceres::Jet<double, 2>;
  const int ie = static_cast<int>(MountTerm::IE);
  int shifted = 0, rotated = 0, tx = 0;
  for (const auto& [el_lo, el_hi] : {std::pair{-2.0, 60.0}, std::pair{10.0, 80.0}}) {
  const auto s = campaign(200, truth, rng, el_lo, el_hi);
  const ObsList obs = prepare(s, NoiseModel{});
  const bool tx_ok = term_supported(obs, MountTerm::TX);
  EXPECT_EQ(tx_ok, el_lo > 6);
  for (int trial = 0; trial < 40; ++trial) {
    Params p;
    p.set_R(truth.T_i_t);
    FreeSet fitted;
    // Trials 0-3: IE alone (the angle-addition path with no trig), then
    // any mixture of terms.
    for (int t = 0; t < kMountTermCount; ++t) {
      if (t == static_cast<int>(MountTerm::TX) && !tx_ok) continue;
      const bool any = trial >= 4 || t == ie;
      if (any && test::uniform(rng, 0, 1) < 0.4)
        p.terms[t] = deg_to_rad(test::uniform(rng, -0.3, 0.3));
      fitted.terms[t] = any && test::uniform(rng, 0, 1) < 0.5;
    }
    if (trial == 0) p.terms = {}, fitted.terms = {}, fitted.terms[ie] = true;
    shifted += p.terms[static_cast<int>(MountTerm::TF)] != 0.0 ||
               p.terms[static_cast<int>(MountTerm::HASA)] != 0.0;
    rotated += p.terms[static_cast<int>(MountTerm::CA)] != 0.0 ||
               p.terms[static_cast<int>(MountTerm::NPAE)] != 0.0;
    tx += fitted.terms[static_cast<int>(MountTerm::TX)];
    const int m = fitted.extra();
    for (std::size_t k = 0; k < obs.size(); k += 5) {
      const Obs& o = obs[k];
      Eigen::Vector2d r;
      JacobianRows J;
      residual_and_jacobian(o, p, p.R(), fitted, r, J);
      ASSERT_EQ(J.cols(), 3 + m);
      std::array<JetT, 4> q;
      for (int c = 0; c < 4; ++c) q[c] = JetT(p.q[c]);
      std::array<JetT, kMountTermCount> terms;
      for (int t = 0, c = 0; t < kMountTermCount; ++t)
        terms[t] = fitted.terms[t] ? JetT(p.terms[t], c++) : JetT(p.terms[t]);
      JetT ref[2];
      residual_t(o, o.u_i.cast<JetT>().eval(), q.data(), terms.data(), ref);
      for (int row = 0; row < 2; ++row) {
        EXPECT_NEAR(r[row], ref[row].a, 1e-15) << "trial " << trial;
        for (int c = 0; c < m; ++c)
          EXPECT_NEAR(J(row, 3 + c), ref[row].v[c], 1e-13) << "trial " << trial << " column " << c;
      }
      const double h = 1e-6;
      for (int c = 0; c < 3; ++c) {
        Eigen::VectorXd d = Eigen::VectorXd::Zero(3 + m);
        d[c] = h;
        const Eigen::Vector2d up = residual_of(o, plus(p, d, fitted).R(), p.terms);
        d[c] = -h;
        const Eigen::Vector2d down = residual_of(o, plus(p, d, fitted).R(), p.terms);
        for (int row = 0; row < 2; ++row)
          EXPECT_NEAR(J(row, c), (up[row] - down[row]) / (2 * h), 1e-8) << "rotation " << c;
      }
      // The measured LOS and its encoder derivatives against mount_los().
      Vec3 w_ref;
      mount_los(p.terms.data(), o.az, o.el, w_ref.data());
      EXPECT_LT((o.measured(p.terms) - w_ref).norm(), 1e-15) << "trial " << trial;
      std::array<Jet2, kMountTermCount> t2;
      for (int t = 0; t < kMountTermCount; ++t) t2[t] = Jet2(p.terms[t]);
      Jet2 w2[3];
      mount_los(t2.data(), Jet2(o.az, 0), Jet2(o.el, 1), w2);
      const Eigen::Matrix<double, 3, 2> dw = o.measured_derivatives(p.terms);
      for (int i = 0; i < 3; ++i)
        for (int c = 0; c < 2; ++c) EXPECT_NEAR(dw(i, c), w2[i].v[c], 1e-14) << "trial " << trial;
    }
  }
  }
  EXPECT_GT(shifted, 10);  // the draws reach the shifted and the rotated forms, and TX
  EXPECT_GT(rotated, 10);
  EXPECT_GT(tx, 5);
}

// Term selection refits the accepted candidate with the noise scale
// re-estimated, from every sighting at the scale the candidate was fitted
// at: the candidate's first round stands for the refit's own. The refit
// that takes it equals the one that redoes it, to the solver's tolerance.
TEST(FineScale, ARefitTakesItsCandidatesFirstRound) {
  std::mt19937_64 rng(test::kSeed + 101);
  const Calibration truth = random_truth(rng, 0.03);
  auto s = campaign(3000, truth, rng);
  for (std::size_t k = 0; k < s.size(); k += 97) s[k].target_n->az_deg += 0.5;  // false targets
  FineOptions opt;
  FineProblem obs(prepare(s, opt.noise), opt.noise);
  FreeSet none;
  const Fit f0 = run_fit(obs, opt, none, true);
  ASSERT_TRUE(f0.first_round);
  FreeSet with_ie;
  with_ie.terms[static_cast<int>(MountTerm::IE)] = true;
  const Fit cand = run_fit(obs, opt, with_ie, true, &f0, /*estimate_scale=*/false);
  ASSERT_TRUE(cand.first_round);
  EXPECT_EQ(cand.first_round->scale.theta, f0.scale.theta);
  const Fit redone = run_fit(obs, opt, with_ie, true, &cand, true, /*reuse_first_round=*/false);
  const Fit taken = run_fit(obs, opt, with_ie, true, &cand, true, /*reuse_first_round=*/true);
  EXPECT_EQ(taken.inlier, redone.inlier);
  EXPECT_LT(std::count(taken.inlier.begin(), taken.inlier.end(), false), 40);
  EXPECT_GE(std::count(taken.inlier.begin(), taken.inlier.end(), false), 30);
  const Eigen::AngleAxisd d(taken.p.R() * redone.p.R().transpose());
  EXPECT_LT(rad_to_deg(d.angle()), 1e-9);
  EXPECT_NEAR(taken.p.terms[0], redone.p.terms[0], deg_to_rad(1e-9));
  for (int g = 0; g < kNoiseGroups; ++g)
    EXPECT_NEAR(taken.scale.theta[g] / redone.scale.theta[g], 1.0, 1e-9);
  EXPECT_NEAR(rad_to_deg(taken.p.terms[0]), 0.03, 0.003);
  // The round taken counts in the fit's effort; one at another scale, of
  // other parameters, or unconverged is not taken.
  Fit marked = cand;
  marked.first_round->status.iterations = 1000;
  EXPECT_GE(run_fit(obs, opt, with_ie, true, &marked, true, true).status.iterations, 1000);
  Fit other = marked;
  other.first_round->scale.theta[0] *= 2;
  EXPECT_LT(run_fit(obs, opt, with_ie, true, &other, true, true).status.iterations, 1000);
  other = marked;
  other.fitted.terms[static_cast<int>(MountTerm::TF)] = true;
  EXPECT_LT(run_fit(obs, opt, with_ie, true, &other, true, true).status.iterations, 1000);
  other = marked;  // nor one that did not converge: the refit's own may
  other.first_round->status.termination = Termination::no_convergence;
  const Fit unconverged = run_fit(obs, opt, with_ie, true, &other, true, true);
  EXPECT_LT(unconverged.status.iterations, 1000);
  EXPECT_TRUE(unconverged.status.converged());
}

// The sightings are prepared on a second thread in batches while they are
// added: across several batches they stay in order and are prepared as
// prepare() does it alone, and a FineSightings dropped unused stops its
// thread.
TEST(FineScale, SightingsPreparedWhileAddedKeepTheirOrder) {
  std::mt19937_64 rng(test::kSeed + 97);
  const Calibration truth = random_truth(rng, 0.02);
  const auto s = campaign(3 * 4096 + 17, truth, rng);
  FineOptions opt;
  opt.terms = TermSelection::none;
  const FineResult r = fine_calibrate(s, opt);
  ASSERT_EQ(r.residuals.size(), s.size());
  const ObsList obs = prepare(s, NoiseModel{});
  const Mat3 R = r.calibration.T_i_t;
  for (std::size_t k = 0; k < s.size(); ++k) {
    ASSERT_EQ(r.residuals[k].id, s[k].id) << k;
    const Eigen::Vector2d v = residual_of(obs[k], R, r.calibration.mount.term_rad);
    EXPECT_EQ(r.residuals[k].az_deg, rad_to_deg(v[0])) << k;
    EXPECT_EQ(r.residuals[k].el_deg, rad_to_deg(v[1])) << k;
  }
  {
    FineSightings unused(opt);
    for (const Sighting& x : s) unused.add(x);
    EXPECT_EQ(unused.size(), s.size());
  }  // joins its thread
}
