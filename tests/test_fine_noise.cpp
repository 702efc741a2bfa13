// The noise scale of the fine calibration (src/fine_noise.cpp): the variance
// components must solve the REML equations, written out here directly
// (undiagonalised, per sighting) rather than in the estimator's transformed
// basis: for each group g, Σ_k v_kᵀ P_k Σ_{k,g} P_k v_k = r_g with
// r_g = Σ_k tr(P_k Σ_{k,g}) − tr(N⁻¹ Σ_k A_kᵀ P_k Σ_{k,g} P_k A_k).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <random>

#include "../src/fine_fit.hpp"
#include "tcal/angle.hpp"
#include "tcal/campaign.hpp"
#include "tcal/fine.hpp"
#include "tcal/pointing.hpp"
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
Estimated estimate(FineProblem& prob, const FreeSet& fitted) {
  FineOptions opt;
  opt.robust = false;
  Estimated x;
  x.fit = run_fit(prob, opt, fitted, true, nullptr, /*estimate_scale=*/false);
  x.e = estimate_noise(prob, x.fit);
  return x;
}

}  // namespace

TEST(FineNoise, VarianceComponentsSolveTheRemlEquations) {
  std::mt19937_64 rng(test::kSeed + 91);
  // True factors: INS attitude 0.25, line of sight 4 (σ × 0.5 and × 2).
  const auto s = campaign(3000, NoiseModel{}.scaled(0.5, 2.0), rng);
  FineProblem prob(prepare(s, NoiseModel{}), NoiseModel{});
  const ObsList& obs = prob.sightings();
  const Estimated x = estimate(prob, FreeSet{});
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
  FineProblem prob(prepare(s, NoiseModel{}), NoiseModel{});
  const ObsList& obs = prob.sightings();
  const Estimated x = estimate(prob, FreeSet{});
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

// ---------------------------------------------------------------------------
// The targets' position error (vehicle GNSS and target survey, ∝ 1/range)
// apart from the rest of the line of sight's: near targets whose positions
// are surveyed to centimetres, told the default profile's metre.

namespace {

/// Near targets at 300 m – 2 km with a 2.1 m lever arm (the target angles
/// in the file already account for it), positions drawn with σ `pos_m`.
CampaignConfig near_config(double pos_m, int n) {
  CampaignConfig cfg = read_campaign_config(std::nullopt);
  cfg.targets = {{20, 300, 5}, {110, 700, -8}, {200, 1200, 15}, {290, 2000, -20}};
  cfg.vehicle_move_m = 30;
  cfg.truth.lever_arm_i_m = {0.3, 2.0, 0.5};
  cfg.noise.position_m = pos_m;
  cfg.sightings = n;
  return cfg;
}

/// RMS pointing error of `cal` on the verification drive, degrees.
double rms_pointing_deg(const Calibration& cal, const SimulatedDrive& v) {
  double s2 = 0;
  for (std::size_t k = 0; k < v.sightings.size(); ++k) {
    const Sighting& s = v.sightings[k];
    const PointingError e =
        pointing_error(display(cal, attitude_at(s, cal.latency_s), *s.encoder), v.true_targets[k]);
    s2 += e.total_deg * e.total_deg;
  }
  return std::sqrt(s2 / v.sightings.size());
}

bool apart(const FineResult& r) {
  return r.noise_method.find("positions apart") != std::string::npos;
}

}  // namespace

TEST(FineNoise, PositionsFarBetterThanToldGetTheirOwnFactor) {
  // RTK positions (2 cm) told as 1 m: one factor for the whole line of
  // sight would leave them 50× under-weighted beside the tracker.
  for (unsigned seed : {1u, 2u, 3u}) {
    const CampaignConfig cfg = near_config(0.02, 60);
    const Campaign c = simulate_campaign(cfg, 100 + seed);
    FineOptions opt;  // the default profile: positions 1 m
    const FineResult r = fine_calibrate(c.calibration.sightings, opt);
    ASSERT_TRUE(apart(r)) << seed << ": " << r.noise_method;
    EXPECT_GT(r.noise_used.position_m, 0.005) << seed;
    EXPECT_LT(r.noise_used.position_m, 0.08) << seed;
    EXPECT_GT(r.noise_positions.likelihood_ratio, 10.83);
    EXPECT_NEAR(r.noise_used.position_m, std::sqrt(r.noise_positions.factor), 1e-12);
    // 50× off: said.
    EXPECT_TRUE(std::any_of(r.warnings.begin(), r.warnings.end(), [](const std::string& w) {
      return w.rfind("the target positions' error is estimated at", 0) == 0;
    })) << seed;
    // Weighted as they are, the calibration points as well as the truth.
    const double truth = rms_pointing_deg(cfg.truth, c.verification);
    const double mine = rms_pointing_deg(r.calibration, c.verification);
    EXPECT_LT(mine, 1.2 * truth) << seed;
  }
}

TEST(FineNoise, PositionsAsToldKeepTheTwoGroups) {
  // The same campaigns with the positions' figure right: the likelihood
  // ratio stays below its 0.1 % point (χ²₁), or the positions carry too
  // little of the redundancy to be tested; the groups stay as they were.
  for (double pos : {0.02, 1.0}) {
    for (unsigned seed : {1u, 2u, 3u}) {
      const CampaignConfig cfg = near_config(pos, 60);
      const Campaign c = simulate_campaign(cfg, 200 + seed);
      FineOptions opt;
      opt.noise = cfg.noise;
      const FineResult r = fine_calibrate(c.calibration.sightings, opt);
      EXPECT_FALSE(apart(r)) << pos << " " << seed << ": " << r.noise_method;
      EXPECT_EQ(r.noise_positions.factor, 0.0);
      // Why, in the file: the ratio tested and kept, or too little of the
      // redundancy in the positions to test it.
      EXPECT_TRUE(r.noise_positions.note.rfind("kept with the line of sight", 0) == 0 ||
                  r.noise_positions.note.rfind("not told apart", 0) == 0)
          << r.noise_positions.note;
      EXPECT_EQ(r.noise_used.position_m, pos * std::sqrt(r.noise_factor[kLosGroup]));
    }
  }
}

TEST(FineNoise, PositionsWorseThanToldAreWeightedDown) {
  // Positions of 0.5 m told as surveyed to 2 cm: their misfit is not the
  // tracker's, and the factor found is theirs (0.5 m within a factor 2).
  for (unsigned seed : {1u, 2u, 3u}) {
    const CampaignConfig cfg = near_config(0.5, 60);
    const Campaign c = simulate_campaign(cfg, 300 + seed);
    FineOptions opt;
    opt.noise.position_m = 0.02;
    const FineResult r = fine_calibrate(c.calibration.sightings, opt);
    ASSERT_TRUE(apart(r)) << seed << ": " << r.noise_method;
    EXPECT_GT(r.noise_used.position_m, 0.25) << seed;
    EXPECT_LT(r.noise_used.position_m, 1.0) << seed;
    // As well as a fit told the true figures (and not estimating them).
    FineOptions told = opt;
    told.noise = cfg.noise;
    told.estimate_noise = false;
    const double best =
        rms_pointing_deg(fine_calibrate(c.calibration.sightings, told).calibration, c.verification);
    const double mine = rms_pointing_deg(r.calibration, c.verification);
    EXPECT_LT(mine, 1.1 * best) << seed;
  }
}

TEST(FineNoise, ThePositionsFactorSolvesTheRemlEquations) {
  // White-box, undiagonalised: with the positions apart, Σ_k = Σ_g C_g with
  // C_INS = θ_INS Q_INS, C_LOS = θ_LOS (Q_LOS − Qp), C_pos = θ_pos Qp, and
  // each component's Σ vᵀP C P v equals its redundancy share (three
  // components' REML: the two stages alternate to it). Positions 0.5 m
  // told 1 cm, and RTK 2 cm told 1 m.
  for (const auto& [truth_m, told_m] : {std::pair{0.5, 0.01}, std::pair{0.02, 1.0}}) {
    const CampaignConfig cfg = near_config(truth_m, 200);
    const Campaign c = simulate_campaign(cfg, 401);
    NoiseModel told;
    told.position_m = told_m;
    FineProblem prob(prepare(c.calibration.sightings, told), told);
    const ObsList& obs = prob.sightings();
    const Estimated x = estimate(prob, FreeSet{});
    ASSERT_GT(x.e.scale.position, 0.0) << x.e.method;
    const NoiseScale& s = x.e.scale;
    const int u = x.fit.fitted.count();
    Eigen::MatrixXd N = Eigen::MatrixXd::Zero(u, u);
    std::array<Eigen::MatrixXd, 3> M{N, N, N};
    std::array<double, 3> num{0, 0, 0}, tr{0, 0, 0};
    const Mat3 R = x.fit.p.R();
    for (std::size_t k = 0; k < obs.size(); ++k) {
      if (!x.fit.inlier[k]) continue;
      Eigen::Vector2d v;
      JacobianRows J;
      residual_and_jacobian(obs[k], x.fit.p, R, x.fit.fitted, v, J);
      const Eigen::Matrix2d qp = obs[k].Qp();
      const std::array<Eigen::Matrix2d, 3> C{s.theta[kInsGroup] * obs[k].Q(kInsGroup),
                                             s.theta[kLosGroup] * (obs[k].Q(kLosGroup) - qp),
                                             s.position * qp};
      const Eigen::Matrix2d P = (C[0] + C[1] + C[2]).inverse();
      N += J.transpose() * P * J;
      for (int g = 0; g < 3; ++g) {
        num[g] += v.dot(P * C[g] * P * v);
        tr[g] += (P * C[g]).trace();
        M[g] += J.transpose() * P * C[g] * P * J;
      }
    }
    const Eigen::MatrixXd Ninv = N.inverse();
    // The alternation stops at 20 rounds or a 1e-6 change: where the
    // positions dominate, the INS and the rest of the line of sight are
    // barely determined and it creeps (the 0.5 m case), so their equations
    // hold to a few per cent, the positions' to 1e-3.
    for (int g = 0; g < 3; ++g)
      EXPECT_NEAR(num[g] / (tr[g] - (Ninv * M[g]).trace()), 1.0, g == 2 ? 1e-3 : 0.05)
          << truth_m << " " << g;
    EXPECT_NEAR(x.e.positions.redundancy, tr[2] - (Ninv * M[2]).trace(), 0.1 * tr[2]);
    EXPECT_NEAR(std::sqrt(s.position) * told_m, truth_m, 0.3 * truth_m);
    // RTK positions told 1 m: the other figures, right, are found so.
    if (truth_m < told_m) {
      EXPECT_NEAR(s.theta[kInsGroup], 1.0, 0.3);
      EXPECT_NEAR(s.theta[kLosGroup], 1.0, 0.3);
    }
  }
}

// estimate_noise() takes the group covariances at the fit's parameters
// whatever the problem held before: its caller need not set them.
TEST(FineNoise, TheEstimateIsAtTheFitsParametersWhateverTheProblemHeld) {
  std::mt19937_64 rng(test::kSeed + 93);
  const auto s = campaign(400, NoiseModel{}.scaled(0.5, 2.0), rng);
  FineProblem prob(prepare(s, NoiseModel{}), NoiseModel{});
  const Estimated x = estimate(prob, FreeSet{});
  // The same fit estimated on a problem left at other parameters (a
  // rotation 5° away, the last whitening at unit factors).
  FineProblem moved(prepare(s, NoiseModel{}), NoiseModel{});
  Params away = x.fit.p;
  away.set_R(euler_to_matrix(EulerRad{0.08, -0.05, 0.09}) * x.fit.p.R());
  moved.whiten(away, NoiseScale{});
  const NoiseEstimate e = estimate_noise(moved, x.fit);
  EXPECT_EQ(e.scale.theta, x.e.scale.theta);
  EXPECT_EQ(e.method, x.e.method);
}
