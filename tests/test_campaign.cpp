#include <gtest/gtest.h>

#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/campaign.hpp"
#include "tcal/error.hpp"
#include "tcal/json_file.hpp"
#include "tcal/pointing.hpp"

using namespace tcal;

TEST(Campaign, SameSeedSameCampaign) {
  const CampaignConfig cfg = campaign_config_from_json(nlohmann::json::object(), "defaults");
  const Campaign a = simulate_campaign(cfg, 7), b = simulate_campaign(cfg, 7),
                 c = simulate_campaign(cfg, 8);
  ASSERT_EQ(a.calibration.sightings.size(), 12u);
  ASSERT_EQ(a.verification.sightings.size(), 20u);
  EXPECT_EQ(a.level_digits, b.level_digits);
  for (std::size_t k = 0; k < a.calibration.sightings.size(); ++k) {
    EXPECT_EQ(a.calibration.sightings[k].encoder->az_deg,
              b.calibration.sightings[k].encoder->az_deg);
    EXPECT_EQ(a.calibration.sightings[k].attitude.heading_deg,
              b.calibration.sightings[k].attitude.heading_deg);
  }
  EXPECT_NE(a.calibration.sightings[0].encoder->az_deg, c.calibration.sightings[0].encoder->az_deg);
}

TEST(Campaign, NoiseFreeSightingsPointExactlyWithTheTruth) {
  nlohmann::json j = {{"noise",
                       {{"heading_deg", 0},
                        {"pitch_deg", 0},
                        {"roll_deg", 0},
                        {"tracking_deg", 0},
                        {"encoder_deg", 0},
                        {"position_m", 0}}},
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

// The message of reading `text` as a campaign description with positions.
std::string config_error(const std::string& text) {
  try {
    JsonKeyPositions pos;
    const nlohmann::json j = parse_json(text, "c.json", &pos);
    campaign_config_from_json(j, JsonChecker("c.json", pos));
  } catch (const InputError& e) {
    return e.what();
  }
  return "accepted";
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

TEST(Campaign, ConfigErrorsAreLocatedWithSuggestions) {
  EXPECT_EQ(config_error("{\"seed\": 1,\n  \"sightngs\": 10}"),
            "c.json:2:3: unknown key 'sightngs' (did you mean 'sightings'?)");
  EXPECT_EQ(config_error("{\"noise\": {\"heading\": 0.1}}"),
            "c.json:1:12: unknown key 'heading' in 'noise' (did you mean 'heading_deg'?)");
  EXPECT_EQ(config_error("{\"truth\": {\"mount\": {\"IEE_deg\": 0.1}}}"),
            "c.json:1:22: unknown key 'IEE_deg' in 'truth/mount' (did you mean 'IE_deg'?)");
  EXPECT_EQ(config_error("{\"xyzzy\": 1}"), "c.json:1:2: unknown key 'xyzzy'");
  // The second target's key, not the first one's.
  EXPECT_EQ(config_error("{\"targets\": [{\"az_deg\": 1},\n {\"az_deg\": 1000}]}"),
            "c.json:2:3: 'az_deg': 1000 is outside [-360, 720]");
}

TEST(Campaign, ConfigNumbersAreCheckedForTypeAndRange) {
  EXPECT_EQ(config_error("{\"seed\": -1}"), "c.json:1:2: 'seed': -1 is outside [0, 4294967295]");
  EXPECT_EQ(config_error("{\"seed\": 4294967296}"),
            "c.json:1:2: 'seed': 4294967296 is outside [0, 4294967295]");
  EXPECT_EQ(config_error("{\"seed\": 2.5}"), "c.json:1:2: 'seed': 2.5 is not a whole number");
  EXPECT_EQ(config_error("{\"sightings\": 2.5}"),
            "c.json:1:2: 'sightings': 2.5 is not a whole number");
  EXPECT_EQ(config_error("{\"tilt_deg\": 200}"), "c.json:1:2: 'tilt_deg': 200 is outside [0, 90]");
  EXPECT_EQ(config_error("{\"level\": {\"digit_mm_per_m\": 0}}"),
            "c.json:1:12: 'digit_mm_per_m': 0 is outside [1e-06, 100]");
  EXPECT_EQ(config_error("{\"truth\": {\"mount\": {\"CA_deg\": 89.9}}}"),
            "c.json:1:22: 'CA_deg': 89.9 is outside [-10, 10]");
  EXPECT_EQ(config_error("{\"site\": {\"h_m\": -7e6}}"),
            "c.json:1:11: 'h_m': -7e+06 is outside [-12000, 1e+07]");
  EXPECT_EQ(config_error("{\"noise\": {\"position_m\": -1}}"),
            "c.json:1:12: 'position_m': -1 is outside [0, 100000]");
  // Whole numbers written as such in floating point are whole.
  EXPECT_EQ(config_error("{\"seed\": 4294967295, \"sightings\": 1e1}"), "accepted");
  EXPECT_EQ(campaign_config_from_json({{"sightings", 1e1}}, "c").sightings, 10);
  EXPECT_EQ(campaign_config_from_json({{"seed", 4294967295u}}, "c").seed, 4294967295u);
}

TEST(Campaign, ClosestKey) {
  EXPECT_EQ(closest_key("sead", {"seed", "site"}), "seed");
  EXPECT_EQ(closest_key("tilt", {"tilt_deg", "seed"}), "tilt_deg");
  EXPECT_EQ(closest_key("completely_else", {"seed", "site"}), "");
}

// The night's and the lever arm's keys go through the same checker as the
// others: located, with suggestions, range-checked.
TEST(Campaign, StarAndLeverArmKeysAreCheckedLikeTheOthers) {
  EXPECT_EQ(config_error("{\"stars\": [{\"ra_deg\": 1, \"dek_deg\": 2}]}"),
            "c.json:1:26: unknown key 'dek_deg' in 'stars/0' (did you mean 'dec_deg'?)");
  EXPECT_EQ(config_error("{\"stars\": [{\"ra_deg\": 1},\n {\"dec_deg\": 95}]}"),
            "c.json:2:3: 'dec_deg': 95 is outside [-90, 90]");
  EXPECT_EQ(config_error("{\"stars\": [{\"ra_deg\": 1, \"dec_deg\": 89, \"parallax_mas\": -1}]}"),
            "c.json:1:41: 'parallax_mas': -1 is outside [0, 1000]");
  EXPECT_EQ(config_error("{\"stars\": {\"ra_deg\": 1}}"),
            "c.json:1:2: 'stars' must be a non-empty array");
  EXPECT_EQ(config_error("{\"nigth_start_utc\": \"2026-04-12T12:00:00Z\"}"),
            "c.json:1:2: unknown key 'nigth_start_utc' (did you mean 'night_start_utc'?)");
  EXPECT_EQ(config_error("{\"night_start_utc\": \"2026-02-30T00:00:00Z\"}")
                .rfind("c.json:1:2: 'night_start_utc': time '2026-02-30T00:00:00Z': bad day", 0),
            0u);
  EXPECT_EQ(config_error("{\"night_duration_s\": -1}"),
            "c.json:1:2: 'night_duration_s': -1 is outside [0, 1e+06]");
  EXPECT_EQ(config_error("{\"min_star_el_deg\": 91}"),
            "c.json:1:2: 'min_star_el_deg': 91 is outside [-90, 90]");
  EXPECT_EQ(config_error("{\"truth\": {\"lever_arn_i_m\": [0, 0, 0]}}"),
            "c.json:1:12: unknown key 'lever_arn_i_m' in 'truth' (did you mean 'lever_arm_i_m'?)");
  EXPECT_EQ(config_error("{\"truth\": {\"lever_arm_i_m\": [1, 2]}}"),
            "c.json:1:12: 'lever_arm_i_m' must be an array of 3 numbers");
  EXPECT_EQ(config_error("{\"truth\": {\"lever_arm_i_m\": [1, \"x\", 2]}}"),
            "c.json:1:12: 'lever_arm_i_m' must be an array of 3 numbers");
  EXPECT_EQ(config_error("{\"truth\": {\"lever_arm_i_m\": [800, 800, 3]}}"),
            "c.json:1:12: 'lever_arm_i_m': length 1131.37 m is outside [0, 1000]");
  EXPECT_EQ(config_error("{\"truth\": {\"lever_arm_i_m\": [0.3, 2, 0.8]},\n \"stars\": [{\"ra_deg\": "
                         "279.2347, \"dec_deg\": 38.7837, \"pm_ra_mas_yr\": 200.9, "
                         "\"pm_dec_mas_yr\": 286.2, \"parallax_mas\": 130.2, \"epoch\": 2000}],\n"
                         " \"night_start_utc\": \"2026-04-12T12:00:00Z\", \"night_duration_s\": "
                         "3600, \"min_star_el_deg\": 10}"),
            "accepted");
}
