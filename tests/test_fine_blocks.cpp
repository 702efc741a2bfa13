// The fine fit's time and lever-arm blocks (issues 12 and 13): the latency
// from INS rates on a simulated track, the lever arm from near targets.
// References: the simulated truth, χ² distributions, and the geometry of
// the track (a latency τ moves the attitude by rate × τ).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>

#include "tcal/angle.hpp"
#include "tcal/campaign.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/pointing.hpp"
#include "tcal/simulate.hpp"
#include "test_support.hpp"

using namespace tcal;

namespace {

Calibration truth_of(std::mt19937_64& rng) {
  Calibration c;
  c.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
  return c;
}

/// A short white-noise track at 10 Hz: 300 sightings of three targets.
TrackConfig short_track(double latency_s) {
  TrackConfig t;
  t.duration_s = 30.0;
  t.rate_hz = 10.0;
  t.segment_s = 5.0;
  t.yaw_period_s = 15.0;
  t.correlation_time_s = 0.0;
  t.latency_s = latency_s;
  return t;
}

/// RMS pointing error of `cal` on `s` against the true targets, the
/// attitude taken at the calibration's latency (what display applies).
double rms_pointing(const Calibration& cal, const std::vector<Sighting>& s,
                    const std::vector<TruePose>& truth) {
  double acc = 0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const AzElDeg d = display(cal, attitude_at(s[k], cal.latency_s), *s[k].encoder);
    acc += std::pow(pointing_error(d, truth[k].target_n).total_deg, 2);
  }
  return std::sqrt(acc / s.size());
}

double angle_between(const Eigen::Matrix3d& a, const Eigen::Matrix3d& b) {
  return rad_to_deg(Eigen::AngleAxisd(a * b.transpose()).angle());
}

}  // namespace

TEST(FineBlocks, TrackLatencyShiftsTheLoggedAttitudeByRateTimesLatency) {
  // The simulator's own bookkeeping, against a second derivation: the
  // logged attitude is the truth at t − τ, so logged + rate·τ is the truth
  // at t to second order: ½ |d²H/dt²| τ² ≤ ½ A ω τ² (5.2e-3° here).
  const TrackConfig c = short_track(0.05);
  std::mt19937_64 rng(test::kSeed);
  TrackConfig quiet = c;
  quiet.noise = NoiseModel{}.scaled(0.0, 0.0);
  quiet.rate_noise_deg_s = 0.0;
  std::vector<TruePose> poses;
  const auto s = simulate_track(Calibration{}, quiet, rng, &poses);
  double worst = 0, worst_raw = 0;
  for (std::size_t k = 0; k < s.size(); ++k) {
    const Attitude a = attitude_at(s[k], c.latency_s);
    worst = std::max(worst, std::abs(wrap_pm180_deg(a.heading_deg - poses[k].attitude.heading_deg)));
    worst_raw = std::max(
        worst_raw, std::abs(wrap_pm180_deg(s[k].attitude.heading_deg - poses[k].attitude.heading_deg)));
  }
  const double bound =
      0.5 * c.yaw_rate_amplitude_deg_s * (2 * kPi / c.yaw_period_s) * c.latency_s * c.latency_s;
  EXPECT_LT(worst, 1.01 * bound);
  EXPECT_GT(worst, 0.9 * bound);  // and it is the second order, not a wrong sign
  EXPECT_GT(worst_raw, 0.4);  // 10°/s × 50 ms = 0.5° at the fastest yaw
}

TEST(FineBlocks, LatencyIsRecoveredWithAnHonestSigma) {
  // Over seeded tracks the standardised latency error follows N(0, 1):
  // mean square 1 (σ of the mean of 40 ≈ 0.22); a σ ×2 gives 0.25, ÷2 gives 4.
  double z2 = 0, worst_ms = 0;
  const int n = 40;
  for (int k = 0; k < n; ++k) {
    std::mt19937_64 rng(test::kSeed + 100 + k);
    const Calibration truth = truth_of(rng);
    const double tau = 0.01 + 0.04 * test::uniform(rng, 0, 1);
    const auto s = simulate_track(truth, short_track(tau), rng);
    FineOptions o;
    o.terms = TermSelection::none;
    const FineResult r = fine_calibrate(s, o);
    ASSERT_TRUE(r.latency_fitted);
    ASSERT_TRUE(r.calibration.latency_sigma_s);
    const double err = r.calibration.latency_s - tau;
    z2 += std::pow(err / *r.calibration.latency_sigma_s, 2);
    worst_ms = std::max(worst_ms, 1e3 * std::abs(err));
  }
  z2 /= n;
  std::printf("latency: mean z^2 %.3f, worst %.3f ms\n", z2, worst_ms);
  EXPECT_GT(z2, 0.5);
  EXPECT_LT(z2, 1.7);
  EXPECT_LT(worst_ms, 5.0);  // "within a few ms"
}

TEST(FineBlocks, IgnoringTheLatencyCostsPointing) {
  // 30 ms at yaw rates to 10°/s is up to 0.3° of heading: far beyond the
  // sensor noise, so the calibration with the latency left at 0 points much
  // worse on an independent track than the one that estimates it, which is
  // close to the true calibration's.
  std::mt19937_64 rng(test::kSeed + 7);
  const Calibration truth = truth_of(rng);
  const TrackConfig c = short_track(0.03);
  const auto cal = simulate_track(truth, c, rng);
  TrackConfig vc = c;
  vc.start_heading_deg = 200;
  std::vector<TruePose> vposes;
  const auto ver = simulate_track(truth, vc, rng, &vposes);
  FineOptions est;
  est.terms = TermSelection::none;
  FineOptions ignore = est;
  ignore.latency_s = 0.0;
  const FineResult a = fine_calibrate(cal, est), b = fine_calibrate(cal, ignore);
  EXPECT_FALSE(b.latency_fitted);
  EXPECT_EQ(b.calibration.latency_s, 0.0);
  Calibration true_cal = truth;
  true_cal.latency_s = c.latency_s;
  const double e_true = rms_pointing(true_cal, ver, vposes);
  const double e_est = rms_pointing(a.calibration, ver, vposes);
  const double e_ign = rms_pointing(b.calibration, ver, vposes);
  std::printf("pointing: true %.5f, est %.5f, ignored %.5f\n", e_true, e_est, e_ign);
  EXPECT_LT(e_est / e_true, 1.10);
  EXPECT_GT(e_ign / e_true, 3.0);
}

TEST(FineBlocks, AGivenLatencyIsAppliedAndNotFitted) {
  std::mt19937_64 rng(test::kSeed + 8);
  const Calibration truth = truth_of(rng);
  const auto s = simulate_track(truth, short_track(0.04), rng);
  FineOptions o;
  o.terms = TermSelection::none;
  o.latency_s = 0.04;
  const FineResult r = fine_calibrate(s, o);
  EXPECT_FALSE(r.latency_fitted);
  EXPECT_EQ(r.calibration.latency_s, 0.04);
  EXPECT_FALSE(r.calibration.latency_sigma_s);
  o.latency_s = 0.0;
  const FineResult w = fine_calibrate(s, o);
  // The right latency gives the smaller residuals by far.
  EXPECT_LT(r.rms_deg * 3, w.rms_deg);
  EXPECT_LT(angle_between(r.calibration.T_i_t, truth.T_i_t), 0.01);
}

TEST(FineBlocks, WithoutRatesOrTurningThereIsNoLatency) {
  std::mt19937_64 rng(test::kSeed + 9);
  const Calibration truth = truth_of(rng);
  auto s = simulate_track(truth, short_track(0.0), rng);
  // Rates that are all zero determine nothing: warned and left at 0.
  for (auto& x : s) x.ins_rate_deg_s = Eigen::Vector3d::Zero();
  FineOptions o;
  o.terms = TermSelection::none;
  const FineResult z = fine_calibrate(s, o);
  EXPECT_FALSE(z.latency_fitted);
  EXPECT_EQ(z.calibration.latency_s, 0.0);
  bool warned = false;
  for (const auto& w : z.warnings) warned |= w.find("latency is not estimated") != std::string::npos;
  EXPECT_TRUE(warned);
  // No rate columns at all: no time block in the parameters.
  for (auto& x : s) x.ins_rate_deg_s.reset();
  const FineResult n = fine_calibrate(s, o);
  EXPECT_FALSE(n.latency_fitted);
  EXPECT_EQ(n.parameters.find("latency_s"), nullptr);
}

namespace {

/// Near targets (300 m – 2 km) with a 2.1 m lever arm, positions to 2 cm;
/// the calibration sightings re-read as if the arm were unknown (0).
Campaign near_campaign(unsigned seed, CampaignConfig& cfg) {
  cfg = read_campaign_config(std::nullopt);
  cfg.targets = {{20, 300, 5}, {110, 700, -8}, {200, 1200, 15}, {290, 2000, -20}};
  cfg.vehicle_move_m = 30;
  cfg.truth.lever_arm_i_m = {0.3, 2.0, 0.5};
  cfg.noise.position_m = 0.02;
  cfg.sightings = 30;
  Campaign c = simulate_campaign(cfg, seed);
  for (Sighting& s : c.calibration.sightings) {
    const TargetAngles a = target_angles(*s.vehicle_position, *s.target_position);
    s.target_n = a.azel();
    s.range_m = a.range_m;
  }
  return c;
}

}  // namespace

TEST(FineBlocks, LeverArmIsRecoveredFromNearTargets) {
  // Issue 13: within 0.15 m, and the σ honest: NEES of the three
  // components ≈ 3 over campaigns (a σ ×2 gives 0.75).
  double nees = 0, worst = 0;
  const int n = 30;
  for (int k = 0; k < n; ++k) {
    CampaignConfig cfg;
    const Campaign c = near_campaign(500 + k, cfg);
    FineOptions o;
    o.noise = cfg.noise;
    o.estimate_lever_arm = true;
    const FineResult r = fine_calibrate(c.calibration.sightings, o);
    ASSERT_TRUE(r.lever_arm_fitted);
    const Eigen::Vector3d d = r.calibration.lever_arm_i_m - cfg.truth.lever_arm_i_m;
    worst = std::max(worst, d.norm());
    const Eigen::Matrix3d C =
        r.parameters.covariance_of({"lever_x_m", "lever_y_m", "lever_z_m"});
    nees += d.dot(C.ldlt().solve(d)) / n;
  }
  std::printf("lever arm: NEES %.3f, worst %.3f m\n", nees, worst);
  EXPECT_LT(worst, 0.15);
  EXPECT_GT(nees, 1.8);
  EXPECT_LT(nees, 4.5);
}

TEST(FineBlocks, LeverArmNeedsNearTargets) {
  std::mt19937_64 rng(test::kSeed + 10);
  const Calibration truth = truth_of(rng);
  const auto s = simulate_track(truth, short_track(0.0), rng);  // angle targets: no range
  FineOptions o;
  o.estimate_lever_arm = true;
  o.latency_s = 0.0;
  try {
    fine_calibrate(s, o);
    FAIL() << "a lever arm was estimated without near targets";
  } catch (const ModelError& e) {
    EXPECT_NE(std::string(e.what()).find("finite range"), std::string::npos) << e.what();
  }
}

TEST(FineBlocks, CorrelatedTrackNoiseKeepsTheSigmaHonest) {
  // Every error a Gauss–Markov process of 0.5 s at 20 Hz: ten successive
  // sightings share their errors. The NEES of the rotation (3 dof) and the
  // latency (1) stays near 4; counted as independent, the sightings would
  // give a covariance about 20× (1 + 2 Σ ρ) too small.
  double nees = 0, corr_time = 0;
  const int n = 25;
  for (int k = 0; k < n; ++k) {
    std::mt19937_64 rng(test::kSeed + 300 + k);
    const Calibration truth = truth_of(rng);
    TrackConfig c = short_track(0.03);
    c.duration_s = 60.0;
    c.rate_hz = 20.0;
    c.correlation_time_s = 0.5;
    const auto s = simulate_track(truth, c, rng);
    FineOptions o;
    o.terms = TermSelection::none;
    const FineResult r = fine_calibrate(s, o);
    const Eigen::AngleAxisd aa(truth.T_i_t * r.calibration.T_i_t.transpose());
    Eigen::Vector4d d;
    d << aa.angle() * aa.axis(), r.calibration.latency_s - c.latency_s;
    Eigen::Matrix4d C = Eigen::Matrix4d::Zero();
    C.topLeftCorner<3, 3>() = r.rotation_covariance();
    const auto t = r.parameters.index("latency_s");
    ASSERT_TRUE(t);
    C(3, 3) = r.parameters.covariance(*t, *t);
    for (int j = 0; j < 3; ++j)
      C(j, 3) = C(3, j) = deg_to_rad(r.parameters.covariance(j, *t));
    nees += d.dot(C.ldlt().solve(d)) / n;
    corr_time += r.correlation_time / n;
  }
  std::printf("correlated track: NEES %.3f (4 dof), correlation time %.1f sightings\n", nees,
              corr_time);
  EXPECT_GT(corr_time, 5.0);
  EXPECT_GT(nees, 2.6);
  EXPECT_LT(nees, 6.0);
}

TEST(FineBlocks, EveryMethodKeepsAGivenLatencyAndLeverArm) {
  // The file must carry what the sightings were taken at, or display would
  // apply another latency than the fit did.
  std::mt19937_64 rng(test::kSeed + 11);
  const Calibration truth = truth_of(rng);
  const auto s = simulate_track(truth, short_track(0.04), rng);
  for (const FineMethod m : {FineMethod::paper, FineMethod::svd, FineMethod::ml}) {
    FineOptions o;
    o.method = m;
    o.latency_s = 0.04;
    o.lever_arm_i_m = {0.1, 0.2, 0.3};
    const std::vector<Sighting> use =
        m == FineMethod::paper ? std::vector<Sighting>{s[0], s[60], s[130]} : s;
    const FineResult r = fine_calibrate(use, o);
    EXPECT_EQ(r.calibration.latency_s, 0.04) << to_string(m);
    EXPECT_EQ(r.calibration.lever_arm_i_m, o.lever_arm_i_m) << to_string(m);
  }
}
