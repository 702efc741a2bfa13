// The noise scale of the fine calibration (src/fine_noise.cpp): the variance
// components must solve the REML equations, written out here directly
// (undiagonalised, per sighting) rather than in the estimator's transformed
// basis: for each group g, Σ_k v_kᵀ P_k Σ_{k,g} P_k v_k = r_g with
// r_g = Σ_k tr(P_k Σ_{k,g}) − tr(N⁻¹ Σ_k A_kᵀ P_k Σ_{k,g} P_k A_k).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <random>

#include "../src/fine_problem.hpp"
#include "tcal/angle.hpp"
#include "tcal/fine.hpp"
#include "tcal/simulate.hpp"
#include "test_support.hpp"

using namespace tcal;
using namespace tcal::fine_detail;

namespace {

std::vector<Sighting> campaign(int n, const NoiseModel& noise, std::mt19937_64& rng) {
  Calibration truth;
  truth.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
  std::vector<Sighting> s;
  for (int k = 0; k < n; ++k) {
    const TruePose pose{{test::uniform(rng, 0, 360), test::uniform(rng, -3, 3), test::uniform(rng, -3, 3)},
                        {test::uniform(rng, 0, 360), test::uniform(rng, -2, 60)}};
    s.push_back(simulate_sighting(truth, pose, noise, rng, std::to_string(k + 1)));
  }
  return s;
}

/// Each group's Σ vᵀPΣ_gPv / r_g at the scale `s`, from first principles.
std::array<double, kNoiseGroups> reml_ratios(const ObsList& obs, const Fit& f,
                                             const NoiseScale& s) {
  const int u = f.fitted.count();
  Eigen::MatrixXd N = Eigen::MatrixXd::Zero(u, u);
  std::array<Eigen::MatrixXd, kNoiseGroups> M{N, N};
  std::array<double, kNoiseGroups> num{0, 0}, tr{0, 0};
  const Mat3 R = f.p.R();
  for (std::size_t k = 0; k < obs.size(); ++k) {
    if (!f.inlier[k]) continue;
    Eigen::Vector2d v;
    JacobianRows J;
    residual_and_jacobian(obs[k], f.p, R, f.fitted, v, J);
    const Eigen::Matrix2d S0 = s.theta[0] * obs[k].Q(0), S1 = s.theta[1] * obs[k].Q(1);
    const Eigen::Matrix2d P = (S0 + S1).inverse();
    N += J.transpose() * P * J;
    const std::array<Eigen::Matrix2d, kNoiseGroups> Sg{S0, S1};
    for (int g = 0; g < kNoiseGroups; ++g) {
      num[g] += v.dot(P * Sg[g] * P * v);
      tr[g] += (P * Sg[g]).trace();
      M[g] += J.transpose() * P * Sg[g] * P * J;
    }
  }
  const Eigen::MatrixXd Ninv = N.inverse();
  std::array<double, kNoiseGroups> ratio{};
  for (int g = 0; g < kNoiseGroups; ++g) ratio[g] = num[g] / (tr[g] - (Ninv * M[g]).trace());
  return ratio;
}

/// A fit of the rotation at the given noise, then the estimate from it.
struct Estimated {
  Fit fit;
  NoiseEstimate e;
};
Estimated estimate(ObsList& obs, const FreeSet& fitted) {
  FineOptions opt;
  opt.robust = false;
  Estimated x;
  x.fit = run_fit(obs, opt, fitted, true, nullptr, /*estimate_scale=*/false);
  x.e = estimate_noise(obs, x.fit);
  return x;
}

}  // namespace

TEST(FineNoise, VarianceComponentsSolveTheRemlEquations) {
  std::mt19937_64 rng(test::kSeed + 91);
  // True factors: INS attitude 0.25, line of sight 4 (σ × 0.5 and × 2).
  const auto s = campaign(3000, NoiseModel{}.scaled(0.5, 2.0), rng);
  ObsList obs = prepare(s, NoiseModel{});
  const Estimated x = estimate(obs, FreeSet{});
  ASSERT_EQ(x.e.method, "variance components");
  const auto ratio = reml_ratios(obs, x.fit, x.e.scale);
  EXPECT_NEAR(ratio[kInsGroup], 1.0, 1e-8);
  EXPECT_NEAR(ratio[kLosGroup], 1.0, 1e-8);
  EXPECT_NEAR(x.e.scale.theta[kInsGroup], 0.25, 0.25 * 0.25);
  EXPECT_NEAR(x.e.scale.theta[kLosGroup], 4.0, 4.0 * 0.1);
  // The groups' redundancies add up to the whole: 2n − u.
  EXPECT_NEAR(x.e.redundancy[0] + x.e.redundancy[1], 2.0 * 3000 - 3, 1e-6);
}

TEST(FineNoise, AGroupWithoutNoiseOfItsOwnReachesTheFloor) {
  // A fixed, perfect INS: every residual is the line of sight's. The REML
  // estimate of the INS factor is then nil or near it, where Förstner's
  // iteration creeps (each step shrinks it by a little less); the estimate
  // must be at the floor or solve its equation, and the line of sight's
  // factor must solve its own.
  std::mt19937_64 rng(test::kSeed + 92);
  NoiseModel truth;
  truth.heading_deg = truth.pitch_deg = truth.roll_deg = 0.0;
  const auto s = campaign(3000, truth, rng);
  ObsList obs = prepare(s, NoiseModel{});
  const Estimated x = estimate(obs, FreeSet{});
  ASSERT_EQ(x.e.method, "variance components");
  const auto ratio = reml_ratios(obs, x.fit, x.e.scale);
  EXPECT_NEAR(ratio[kLosGroup], 1.0, 1e-8);
  const double share = x.e.scale.theta[kInsGroup] / x.e.scale.theta[kLosGroup];
  EXPECT_LT(share, 1e-2);
  if (share > 1.000001e-6) {
    EXPECT_NEAR(ratio[kInsGroup], 1.0, 1e-8) << "share " << share;
  }
  EXPECT_NEAR(x.e.scale.theta[kLosGroup], 1.0, 0.1);
}
