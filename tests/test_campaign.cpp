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
