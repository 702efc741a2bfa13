#include <gtest/gtest.h>

#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/campaign.hpp"
#include "tcal/error.hpp"
#include "tcal/pointing.hpp"

using namespace tcal;

TEST(Campaign, SameSeedSameCampaign) {
  const CampaignConfig cfg = campaign_config_from_json(nlohmann::json::object(), "defaults");
  const Campaign a = simulate_campaign(cfg, 7), b = simulate_campaign(cfg, 7), c = simulate_campaign(cfg, 8);
  ASSERT_EQ(a.calibration.sightings.size(), 12u);
  ASSERT_EQ(a.verification.sightings.size(), 20u);
  EXPECT_EQ(a.level_digits, b.level_digits);
  for (std::size_t k = 0; k < a.calibration.sightings.size(); ++k) {
    EXPECT_EQ(a.calibration.sightings[k].encoder->az_deg, b.calibration.sightings[k].encoder->az_deg);
    EXPECT_EQ(a.calibration.sightings[k].attitude.heading_deg,
              b.calibration.sightings[k].attitude.heading_deg);
  }
  EXPECT_NE(a.calibration.sightings[0].encoder->az_deg, c.calibration.sightings[0].encoder->az_deg);
}

TEST(Campaign, NoiseFreeSightingsPointExactlyWithTheTruth) {
  nlohmann::json j = {{"noise",
                       {{"heading_deg", 0}, {"pitch_deg", 0}, {"roll_deg", 0}, {"tracking_deg", 0},
                        {"encoder_deg", 0}, {"position_m", 0}}},
                      {"truth", {{"mount", {{"IE_deg", 0.05}, {"CA_deg", -0.02}}}}}};
  const CampaignConfig cfg = campaign_config_from_json(j, "cfg");
  const Campaign c = simulate_campaign(cfg, 3);
  for (std::size_t k = 0; k < c.verification.sightings.size(); ++k) {
    const Sighting& s = c.verification.sightings[k];
    const PointingError e = pointing_error(display(cfg.truth, s.attitude, *s.encoder), *s.target_n);
    EXPECT_LT(e.total_deg, 1e-9);
    EXPECT_LT(pointing_error(*s.target_n, c.verification.true_targets[k]).total_deg, 1e-9);
  }
  // The level session, quantised to digits, gives the truth's pitch/roll offsets
  // within the level's resolution.
  const CoarseResult r = coarse_calibrate(coarse_input(cfg, c));
  EXPECT_NEAR(r.elevation_index_deg, 0.05, cfg.level.resolution_deg());
}

TEST(Campaign, BadConfigIsRefused) {
  EXPECT_THROW(campaign_config_from_json({{"sightings", "many"}}, "c"), InputError);
  EXPECT_THROW(campaign_config_from_json({{"sightings", 0}}, "c"), InputError);
  EXPECT_THROW(campaign_config_from_json({{"targets", nlohmann::json::array()}}, "c"), InputError);
  EXPECT_THROW(campaign_config_from_json({{"site", {{"lat_deg", 95}}}}, "c"), InputError);
  EXPECT_THROW(campaign_config_from_json({{"noise", {{"bogus", 1}}}}, "c"), InputError);
}

namespace {
nlohmann::json noise_free() {
  return {{"heading_deg", 0}, {"pitch_deg", 0}, {"roll_deg", 0}, {"tracking_deg", 0},
          {"encoder_deg", 0}, {"position_m", 0}};
}
}  // namespace

TEST(Campaign, NearTargetsWithALeverArmPointExactlyWithTheTruth) {
  nlohmann::json j = {{"noise", noise_free()},
                      {"truth", {{"lever_arm_i_m", {0.4, 2.0, 1.1}}}},
                      {"vehicle_move_m", 30},
                      {"targets", {{{"az_deg", 30}, {"range_m", 300}, {"dh_m", 5}},
                                   {{"az_deg", 200}, {"range_m", 1500}, {"dh_m", -10}}}}};
  const CampaignConfig cfg = campaign_config_from_json(j, "cfg");
  EXPECT_EQ(cfg.truth.lever_arm_i_m, Eigen::Vector3d(0.4, 2.0, 1.1));
  const Campaign c = simulate_campaign(cfg, 5);
  for (std::size_t k = 0; k < c.verification.sightings.size(); ++k) {
    const Sighting& s = c.verification.sightings[k];
    EXPECT_LT(pointing_error(display(cfg.truth, s.attitude, *s.encoder), *s.target_n).total_deg,
              1e-9);
    EXPECT_LT(pointing_error(*s.target_n, c.verification.true_targets[k]).total_deg, 1e-9);
    // Without the arm the 300 m target is off by ≈ 2 m / 300 m.
    const TargetAngles plain = target_angles(*s.vehicle_position, *s.target_position);
    if (*s.range_m < 400) {
      EXPECT_GT(pointing_error(plain.azel(), *s.target_n).total_deg, 0.1);
    }
  }
}

TEST(Campaign, StarsAsTargets) {
  nlohmann::json j = {{"noise", noise_free()},
                      {"stars",
                       {{{"ra_deg", 213.9153}, {"dec_deg", 19.1824}},  // Arcturus
                        {{"ra_deg", 279.2347}, {"dec_deg", 38.7837}},  // Vega
                        {{"ra_deg", 101.2872}, {"dec_deg", -16.7161}}}},  // Sirius
                      {"night_start_utc", "2026-04-12T11:00:00Z"},
                      {"night_duration_s", 6 * 3600},
                      {"min_star_el_deg", 15}};
  const CampaignConfig cfg = campaign_config_from_json(j, "cfg");
  const Campaign c = simulate_campaign(cfg, 9);
  for (std::size_t k = 0; k < c.calibration.sightings.size(); ++k) {
    const Sighting& s = c.calibration.sightings[k];
    EXPECT_EQ(s.target_source, TargetSource::star);
    EXPECT_FALSE(s.range_m.has_value());
    EXPECT_GE(s.target_n->el_deg, 15.0);
    EXPECT_LT(pointing_error(display(cfg.truth, s.attitude, *s.encoder), *s.target_n).total_deg,
              1e-9);
  }
  EXPECT_THROW(campaign_config_from_json({{"stars", nlohmann::json::array()}}, "c"), InputError);
  EXPECT_THROW(campaign_config_from_json({{"stars", {{{"ra_deg", 1}}}}, {"night_start_utc", "x"}},
                                         "c"),
               InputError);
  EXPECT_THROW(campaign_config_from_json({{"truth", {{"lever_arm_i_m", {1, 2}}}}}, "c"),
               InputError);
  // A star that never rises is refused, not silently used.
  nlohmann::json south = j;
  south["stars"] = {{{"ra_deg", 95.99}, {"dec_deg", -52.7}}};  // Canopus from 43.9° N
  EXPECT_THROW(simulate_campaign(campaign_config_from_json(south, "c"), 1), InputError);
}
