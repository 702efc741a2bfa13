#pragma once
/// @file campaign.hpp
/// A whole simulated calibration campaign — indoor level session, field
/// calibration drive and verification drive — from a described truth
/// (docs/simulate.md). Used by `tcal simulate` (to files) and `tcal study`
/// (in memory, many campaigns).
///
/// Conventions as in simulate.hpp; positions WGS84, angles degrees. The
/// sightings hold *measured* values: noisy INS attitude, encoders and
/// positions, with `target_n` computed from the measured positions.

#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tcal/calibration.hpp"
#include "tcal/celestial.hpp"
#include "tcal/coarse.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/json_file.hpp"
#include "tcal/noise_model.hpp"
#include "tcal/sightings.hpp"

namespace tcal {

struct CampaignTarget {
  double az_deg = 239.712;   ///< from the site
  double range_m = 10000.0;  ///< along the ellipsoid
  double dh_m = -20.0;       ///< height above the site
};

struct CampaignConfig {
  unsigned seed = 1;
  Calibration truth;  ///< T_i_t and mount terms
  NoiseModel noise;
  GeodeticPosition site{43.88, 125.35, 220.0};
  std::vector<CampaignTarget> targets{CampaignTarget{}};
  int sightings = 12;
  int verification = 20;
  double tilt_deg = 2.5;
  double vehicle_move_m = 300.0;
  /// Stars as the targets (SPEC 5.3) instead of `targets` when non-empty:
  /// sighting k at `night_start_utc` + k/count × `night_duration_s`, of the
  /// first star (from k mod count) above `min_star_el_deg` from the vehicle.
  /// Their n-frame angles are observed places with the standard atmosphere
  /// (the same in truth and measurement: refraction errors not simulated).
  std::vector<Star> stars;
  std::string night_start_utc = "2026-04-12T12:00:00Z";
  double night_duration_s = 4 * 3600.0;
  double min_star_el_deg = 20.0;
  Attitude level_attitude{15.0, 0.12, -0.21};  ///< INS attitude indoors
  double level_encoder_el_deg = 0.0;
  ElectronicLevel level;
};

/// Reads a campaign description (every key optional, defaults above; the
/// truth defaults to the paper-like α = −1.088°, β = 0.186°, γ = −0.051°,
/// no lever arm). The truth's `lever_arm_i_m` is applied to the true target
/// directions and, as a known lever arm, to the measured ones.
/// Throws tcal::InputError at the key (file:line:col when `in` knows the
/// positions) for an unknown key (with the closest known one), a value of
/// the wrong type (`seed`, `sightings`, `verification` are whole numbers) or
/// out of range (seed 0..2^32−1, tilt_deg 0..90, level digit_mm_per_m > 0,
/// mount terms within ±10°, lever arm at most 1000 m long, stars as
/// observe_star() accepts them, night_start_utc an ISO 8601 UTC time,
/// night_duration_s 0..10^6, min_star_el_deg ±90°, angles and positions as
/// in the CSV inputs).
CampaignConfig campaign_config_from_json(const nlohmann::json& j, const JsonChecker& in);
/// As above, without positions (messages name `source` only).
CampaignConfig campaign_config_from_json(const nlohmann::json& j, const std::string& source);
/// The description in a JSON file, or every default when `path` is empty.
CampaignConfig read_campaign_config(const std::optional<std::string>& path);

/// Where and how one sighting is taken (a stop of the vehicle): the true
/// vehicle position and INS attitude and which target is sighted.
struct CampaignStop {
  GeodeticPosition vehicle;
  Attitude attitude;
  /// Index into the config's `targets`, or into its `stars` when it has them.
  std::size_t target = 0;
  /// Stars only: the instant, a quasi Julian date of UTC (jd1 + jd2 of utc_time.hpp).
  double jd = 0.0;
};

/// One drive: measured sightings and the true target angles of each, and
/// the stops they were taken at.
struct SimulatedDrive {
  std::vector<Sighting> sightings;
  std::vector<AzElDeg> true_targets;
  std::vector<CampaignStop> stops;
};

struct Campaign {
  /// Level readings at azimuth 0, 180, 90 in whole digits, and the INS
  /// pitch/roll read indoors.
  std::array<double, 3> level_digits{};
  double ins_pitch_deg = 0.0, ins_roll_deg = 0.0;
  SimulatedDrive calibration, verification;
};

/// Simulates the campaign with `seed` (the same seed gives the same
/// campaign, bit for bit).
Campaign simulate_campaign(const CampaignConfig& cfg, unsigned seed);

/// The geodetic positions of the config's `targets` (from the site, on the
/// WGS84 ellipsoid).
std::vector<GeodeticPosition> campaign_target_positions(const CampaignConfig& cfg);

/// The drive of given stops (e.g. a plan, plan.hpp), measured with the
/// campaign's truth and noise exactly as simulate_campaign() measures its
/// own stops; sighting ids are `prefix` + 1, 2, …. With zero noise the
/// sightings are the true values (to ~1e-9°). Throws tcal::InputError for a
/// stop whose target is not in the config.
SimulatedDrive simulate_stops(const CampaignConfig& cfg, const std::vector<CampaignStop>& stops,
                              unsigned seed, const std::string& prefix = "s");

/// Candidate stops of a typical site, for planning studies (bench_plan,
/// test_plan): 60 along a road that runs north-east from the site (headings
/// 20°–50°, nearly level) and 12 at turnouts where the vehicle can face any
/// way and stand on a ramp (tilts to 2.5°); each sights the config's
/// targets in turn. Seeded: the same seed gives the same stops.
std::vector<CampaignStop> road_site_stops(const CampaignConfig& cfg, unsigned seed);

/// The stops of a plan (`tcal plan -o PLAN.csv`, SPEC 5.4) as the stops of
/// `cfg`: its calibration rows (with an `order` column: only those with an
/// order, in that order) and its verification rows, each row's target the
/// config target within 1 m of its `target_lat_deg`, `target_lon_deg`,
/// `target_h_m`. Throws tcal::InputError at file:line:column for a missing
/// column, a bad number, an unknown role or a target the config lacks;
/// star campaigns are refused (their plan rows carry no position).
struct PlanStops {
  std::vector<CampaignStop> calibration, verification;
};
PlanStops plan_stops_from_csv(std::istream& in, const std::string& source,
                              const CampaignConfig& cfg);

/// The campaign's level session as the input of coarse_calibrate().
CoarseInput coarse_input(const CampaignConfig& cfg, const Campaign& c);

}  // namespace tcal
