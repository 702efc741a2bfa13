// tcal plan's prediction (plan.hpp): against a closed form, against Monte
// Carlo fits of the same plan, and the greedy choice against random plans.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "tcal/angle.hpp"
#include "tcal/campaign.hpp"
#include "tcal/direction.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/plan.hpp"
#include "tcal/pointing.hpp"
#include "tcal/rotation.hpp"
#include "tcal/simulate.hpp"

using namespace tcal;
using json = nlohmann::json;

namespace {

CampaignConfig quiet(CampaignConfig c) {
  c.noise = NoiseModel{0, 0, 0, 0, 0, 0, 0};
  return c;
}

PlanOptions options_for(const CampaignConfig& cfg) {
  PlanOptions po;
  for (int t = 0; t < kMountTermCount; ++t)
    po.terms[static_cast<std::size_t>(t)] =
        cfg.truth.mount.term_rad[static_cast<std::size_t>(t)] != 0;
  po.lever_arm_i_m = cfg.truth.lever_arm_i_m;
  return po;
}

/// √(mean over campaigns and verification rows of the squared calibration
/// error) of default fits of `stops` measured with fresh noise.
double monte_carlo(const CampaignConfig& cfg, const std::vector<CampaignStop>& stops,
                   const SimulatedDrive& ver, const PlanOptions& po, int seeds, unsigned seed0) {
  double s2 = 0;
  std::size_t n = 0;
  for (int k = 0; k < seeds; ++k) {
    const SimulatedDrive d = simulate_stops(cfg, stops, seed0 + static_cast<unsigned>(k));
    FineOptions fo;
    fo.noise = cfg.noise;
    fo.lever_arm_i_m = cfg.truth.lever_arm_i_m;
    const bool any = std::any_of(po.terms.begin(), po.terms.end(), [](bool b) { return b; });
    fo.terms = any ? TermSelection::list : TermSelection::none;
    fo.term_list = po.terms;
    const FineResult r = fine_calibrate(d.sightings, fo);
    for (std::size_t v = 0; v < ver.sightings.size(); ++v) {
      const Sighting& s = ver.sightings[v];
      const double e =
          pointing_error(display(r.calibration, s.attitude, *s.encoder), ver.true_targets[v])
              .total_deg;
      s2 += e * e;
      ++n;
    }
  }
  return std::sqrt(s2 / static_cast<double>(n));
}

CampaignConfig bundled() {
  return read_campaign_config(std::string(TCAL_EXAMPLES) + "/campaign/config.json");
}

CampaignConfig axis_config() {
  return campaign_config_from_json(json::parse(R"({
    "seed": 7, "truth": {"mount": {"IE_deg": 0.02, "CA_deg": -0.015, "NPAE_deg": 0.01}},
    "targets": [{"az_deg": 30, "range_m": 8000, "dh_m": 0}, {"az_deg": 150, "range_m": 3000, "dh_m": 1700},
                {"az_deg": 260, "range_m": 5000, "dh_m": 900}],
    "sightings": 24, "tilt_deg": 4})"),
                                   "axis");
}

}  // namespace

// Only the tracker noise (isotropic σ in the tangent plane), no terms: the
// information of a sighting about the small rotation of T_i_t is
// (I − v vᵀ)/σ², v its LOS in t, and the pointing variance of a
// verification direction w is trace((I − w wᵀ) C): a second derivation
// with no Jacobian, no whitening and no parameter packing.
TEST(Plan, MatchesTheClosedFormForTrackerNoiseOnly) {
  CampaignConfig cfg = bundled();
  cfg.truth.mount = MountModel{};
  cfg.noise = NoiseModel{0, 0, 0, 0.003, 0, 0, 0};
  const Campaign q = simulate_campaign(quiet(cfg), cfg.seed);
  const PlanPrediction p = predict_calibration(q.calibration.sightings, q.verification.sightings,
                                               cfg.truth, cfg.noise, PlanOptions{});
  ASSERT_TRUE(p.determined);
  const double s = deg_to_rad(0.003);
  Eigen::Matrix3d F = Eigen::Matrix3d::Zero();
  auto los_t = [&](const Sighting& x) -> Eigen::Vector3d {
    return cfg.truth.T_n_t(x.attitude) *
           direction_from_azel_rad(deg_to_rad(x.target_n->az_deg), deg_to_rad(x.target_n->el_deg));
  };
  for (const auto& x : q.calibration.sightings) {
    const Eigen::Vector3d v = los_t(x);
    F += (Eigen::Matrix3d::Identity() - v * v.transpose()) / (s * s);
  }
  const Eigen::Matrix3d C = F.inverse();
  double acc = 0;
  for (const auto& x : q.verification.sightings) {
    const Eigen::Vector3d w = los_t(x);
    acc += ((Eigen::Matrix3d::Identity() - w * w.transpose()) * C).trace();
  }
  const double want = rad_to_deg(std::sqrt(acc / q.verification.sightings.size()));
  EXPECT_NEAR(p.predicted_pointing_sigma_deg, want, 1e-6 * want);
  // σ of the rotation about t's axes, degrees.
  for (int a = 0; a < 3; ++a)
    EXPECT_NEAR(p.parameters.fitted()[static_cast<std::size_t>(a)]->sigma,
                rad_to_deg(std::sqrt(C(a, a))), 1e-6 * rad_to_deg(std::sqrt(C(a, a))));
}

TEST(Plan, ScalesWithTheNoise) {
  const CampaignConfig cfg = bundled();
  const Campaign q = simulate_campaign(quiet(cfg), cfg.seed);
  const PlanOptions po = options_for(cfg);
  const double a = predict_calibration(q.calibration.sightings, q.verification.sightings, cfg.truth,
                                       cfg.noise, po)
                       .predicted_pointing_sigma_deg;
  const double b = predict_calibration(q.calibration.sightings, q.verification.sightings, cfg.truth,
                                       cfg.noise.scaled(2, 2), po)
                       .predicted_pointing_sigma_deg;
  EXPECT_NEAR(b / a, 2.0, 1e-6);
}

// The prediction against Monte Carlo fits of the same plan (the benchmark
// does 200 campaigns and four configurations; docs/plan.md). 60 campaigns
// estimate the RMS to about ±6 %; the bound ±25 % fails for a σ off by 2
// (or √2, the ×2 of the tangent-to-rotation factor).
TEST(Plan, AgreesWithMonteCarloOnTheBundledCampaign) {
  const CampaignConfig cfg = bundled();
  const Campaign q = simulate_campaign(quiet(cfg), cfg.seed);
  const PlanOptions po = options_for(cfg);
  ASSERT_TRUE(po.terms[static_cast<int>(MountTerm::IE)]);
  const PlanPrediction p = predict_calibration(q.calibration.sightings, q.verification.sightings,
                                               cfg.truth, cfg.noise, po);
  ASSERT_TRUE(p.determined);
  EXPECT_EQ(p.parameters.fitted_names(),
            (std::vector<std::string>{"rot_x", "rot_y", "rot_z", "IE"}));
  const double mc = monte_carlo(cfg, q.calibration.stops, q.verification, po, 60, 100);
  EXPECT_GT(mc / p.predicted_pointing_sigma_deg, 0.75)
      << mc << " vs " << p.predicted_pointing_sigma_deg;
  EXPECT_LT(mc / p.predicted_pointing_sigma_deg, 1.25)
      << mc << " vs " << p.predicted_pointing_sigma_deg;
}

TEST(Plan, AgreesWithMonteCarloWithAxisTerms) {
  const CampaignConfig cfg = axis_config();
  const Campaign q = simulate_campaign(quiet(cfg), cfg.seed);
  const PlanOptions po = options_for(cfg);
  const PlanPrediction p = predict_calibration(q.calibration.sightings, q.verification.sightings,
                                               cfg.truth, cfg.noise, po);
  ASSERT_TRUE(p.determined);
  EXPECT_EQ(p.parameters.fitted().size(), 6u);
  const double mc = monte_carlo(cfg, q.calibration.stops, q.verification, po, 40, 200);
  EXPECT_GT(mc / p.predicted_pointing_sigma_deg, 0.75)
      << mc << " vs " << p.predicted_pointing_sigma_deg;
  EXPECT_LT(mc / p.predicted_pointing_sigma_deg, 1.25)
      << mc << " vs " << p.predicted_pointing_sigma_deg;
}

TEST(Plan, WarnsOfWhatThePlanCannotDetermine) {
  const CampaignConfig cfg = bundled();  // targets within 0.5° of the horizon
  const Campaign q = simulate_campaign(quiet(cfg), cfg.seed);
  PlanOptions po;
  po.terms[static_cast<int>(MountTerm::IE)] = true;
  po.terms[static_cast<int>(MountTerm::TF)] = true;  // cos E ≈ 1: IE's twin here
  const PlanPrediction p = predict_calibration(q.calibration.sightings, q.verification.sightings,
                                               cfg.truth, cfg.noise, po);
  bool named = false;
  for (const auto& w : p.warnings)
    named = named || (w.find("IE") != std::string::npos && w.find("TF") != std::string::npos);
  EXPECT_TRUE(named);
  // One stop: two directions are needed for a rotation.
  const PlanPrediction one = predict_calibration(
      {q.calibration.sightings[0]}, q.verification.sightings, cfg.truth, cfg.noise, PlanOptions{});
  EXPECT_FALSE(one.determined);
  EXPECT_TRUE(std::isinf(one.predicted_pointing_sigma_deg));
  EXPECT_FALSE(one.warnings.empty());
  EXPECT_THROW(predict_calibration({}, q.verification.sightings, cfg.truth, cfg.noise, po),
               InputError);
}

// The greedy choice: its figure falls stop by stop, ends at the prediction
// of the chosen set, and beats random plans of the same size by far.
TEST(Plan, ChosenStopsBeatRandomOnes) {
  const CampaignConfig cfg = bundled();
  const Campaign q = simulate_campaign(quiet(cfg), cfg.seed);
  const SimulatedDrive cand = simulate_stops(quiet(cfg), road_site_stops(cfg, 4), 1, "c");
  const PlanOptions po = options_for(cfg);
  const PlanChoice ch =
      choose_stops(cand.sightings, q.verification.sightings, cfg.truth, cfg.noise, po, 6);
  ASSERT_EQ(ch.order.size(), 6u);
  std::vector<Sighting> chosen;
  for (std::size_t k : ch.order) chosen.push_back(cand.sightings[k]);
  const double last = ch.predicted_after_each_stop_deg.back();
  for (std::size_t k = 1; k < 6; ++k)
    EXPECT_LE(ch.predicted_after_each_stop_deg[k], ch.predicted_after_each_stop_deg[k - 1]);
  EXPECT_NEAR(last,
              predict_calibration(chosen, q.verification.sightings, cfg.truth, cfg.noise, po)
                  .predicted_pointing_sigma_deg,
              1e-9);
  std::mt19937_64 rng(3);
  std::vector<double> random;
  for (int r = 0; r < 50; ++r) {
    std::vector<std::size_t> idx(cand.sightings.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::shuffle(idx.begin(), idx.end(), rng);
    std::vector<Sighting> pick;
    for (int k = 0; k < 6; ++k) pick.push_back(cand.sightings[idx[static_cast<std::size_t>(k)]]);
    random.push_back(predict_calibration(pick, q.verification.sightings, cfg.truth, cfg.noise, po)
                         .predicted_pointing_sigma_deg);
  }
  std::sort(random.begin(), random.end());
  EXPECT_LT(1.5 * last, random[random.size() / 2]) << last << " vs " << random[random.size() / 2];
  // Fits of the chosen plan do what the prediction says.
  std::vector<CampaignStop> stops;
  for (std::size_t k : ch.order) stops.push_back(cand.stops[k]);
  const double mc = monte_carlo(cfg, stops, q.verification, po, 40, 300);
  EXPECT_GT(mc / last, 0.75);
  EXPECT_LT(mc / last, 1.25);
  EXPECT_THROW(choose_stops(cand.sightings, q.verification.sightings, cfg.truth, cfg.noise, po, 73),
               InputError);
}

// Noise-free stops are the truth: the true calibration shows each
// verification target where it is.
TEST(Plan, QuietStopsAreTheTruth) {
  const CampaignConfig cfg = bundled();
  const Campaign q = simulate_campaign(quiet(cfg), cfg.seed);
  ASSERT_EQ(q.verification.stops.size(), q.verification.sightings.size());
  for (std::size_t v = 0; v < q.verification.sightings.size(); ++v) {
    const Sighting& s = q.verification.sightings[v];
    EXPECT_LT(
        pointing_error(display(cfg.truth, s.attitude, *s.encoder), q.verification.true_targets[v])
            .total_deg,
        1e-8);
  }
  // simulate_stops measures the stops again: same geometry, fresh noise.
  const SimulatedDrive d = simulate_stops(cfg, q.calibration.stops, 5);
  ASSERT_EQ(d.sightings.size(), q.calibration.sightings.size());
  for (std::size_t k = 0; k < d.sightings.size(); ++k) {
    EXPECT_NEAR(d.sightings[k].attitude.heading_deg,
                q.calibration.sightings[k].attitude.heading_deg, 0.2);
    EXPECT_NEAR(d.true_targets[k].az_deg, q.calibration.true_targets[k].az_deg, 1e-9);
  }
  CampaignStop bad = q.calibration.stops[0];
  bad.target = 7;
  EXPECT_THROW(simulate_stops(cfg, {bad}, 1), InputError);
}

// A track with INS rates (SPEC 5.1): the latency joins the fitted
// parameters, and its predicted σ and the predicted pointing error agree
// with fits of noisy tracks (white errors, no rate noise: the fit's model).
TEST(Plan, PredictsTheLatencyOfATrack) {
  Calibration truth;
  truth.T_i_t = euler_to_matrix({deg_to_rad(2.0), deg_to_rad(-0.3), deg_to_rad(0.4)});
  TrackConfig tc;
  tc.duration_s = 120.0;
  tc.rate_hz = 4.0;
  tc.correlation_time_s = 0.0;
  tc.rate_noise_deg_s = 0.0;
  truth.latency_s = tc.latency_s;
  TrackConfig still = tc;
  still.noise = NoiseModel{0, 0, 0, 0, 0, 0, 0};
  std::mt19937_64 rng0(1);
  std::vector<TruePose> poses;
  const std::vector<Sighting> plan = simulate_track(truth, still, rng0, &poses);
  PlanOptions po;
  const PlanPrediction p = predict_calibration(plan, plan, truth, tc.noise, po);
  ASSERT_TRUE(p.determined);
  ASSERT_TRUE(p.parameters.index("latency_s"));
  const double sigma_latency = p.parameters.find("latency_s")->sigma;
  PlanOptions no_latency = po;
  no_latency.latency = false;
  EXPECT_FALSE(
      predict_calibration(plan, plan, truth, tc.noise, no_latency).parameters.index("latency_s"));
  double s2 = 0, l2 = 0;
  std::size_t n = 0;
  const int seeds = 30;
  for (int k = 0; k < seeds; ++k) {
    std::mt19937_64 rng(100 + k);
    FineOptions fo;
    fo.noise = tc.noise;
    const FineResult r = fine_calibrate(simulate_track(truth, tc, rng), fo);
    ASSERT_TRUE(r.latency_fitted);
    l2 += std::pow(r.calibration.latency_s - tc.latency_s, 2);
    for (std::size_t v = 0; v < plan.size(); ++v) {
      const Sighting& s = plan[v];
      const double e = pointing_error(display(r.calibration,
                                              attitude_at(s, r.calibration.latency_s), *s.encoder),
                                      poses[v].target_n)
                           .total_deg;
      s2 += e * e;
      ++n;
    }
  }
  const double mc = std::sqrt(s2 / static_cast<double>(n));
  const double mc_latency = std::sqrt(l2 / seeds);
  EXPECT_GT(mc / p.predicted_pointing_sigma_deg, 0.75)
      << mc << " vs " << p.predicted_pointing_sigma_deg;
  EXPECT_LT(mc / p.predicted_pointing_sigma_deg, 1.25)
      << mc << " vs " << p.predicted_pointing_sigma_deg;
  EXPECT_GT(mc_latency / sigma_latency, 0.7) << mc_latency << " vs " << sigma_latency;
  EXPECT_LT(mc_latency / sigma_latency, 1.3) << mc_latency << " vs " << sigma_latency;
}
