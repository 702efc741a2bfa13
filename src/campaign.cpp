#include "tcal/campaign.hpp"

#include <fmt/format.h>

#include <GeographicLib/Geocentric.hpp>
#include <GeographicLib/Geodesic.hpp>
#include <GeographicLib/LocalCartesian.hpp>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <limits>
#include <random>
#include <set>
#include <sstream>

#include "tcal/angle.hpp"
#include "tcal/csv.hpp"
#include "tcal/error.hpp"
#include "tcal/json_file.hpp"
#include "tcal/lever_arm.hpp"
#include "tcal/simulate.hpp"

namespace tcal {
namespace {

using json = nlohmann::json;

/// The measurement of one stop: the true target direction from the true
/// vehicle position, then the sighting with its noise, the noisy vehicle
/// and target positions (or the star re-observed from the noisy vehicle
/// position). The draws are in the order simulate_drive() always made them.
void measure_stop(const CampaignConfig& cfg, const CampaignStop& stop,
                  const std::vector<GeodeticPosition>& targets, std::mt19937_64& rng,
                  const std::string& id, SimulatedDrive& d) {
  std::normal_distribution<double> g(0.0, 1.0);
  NoiseModel sight_noise = cfg.noise;
  sight_noise.target_angle_deg = 0;  // the positions carry the target error
  const double sp = cfg.noise.position_m;
  auto noisy = [&](const GeodeticPosition& p) {
    GeodeticPosition q;
    const GeographicLib::LocalCartesian at(p.lat_deg, p.lon_deg, p.h_m);
    const double e = sp * g(rng), n = sp * g(rng), up = sp * g(rng);
    at.Reverse(e, n, up, q.lat_deg, q.lon_deg, q.h_m);
    return q;
  };
  const Eigen::Vector3d& lever = cfg.truth.lever_arm_i_m;
  TruePose pose;
  pose.attitude = stop.attitude;
  ObservingConditions sky;
  const Star* star = cfg.stars.empty() ? nullptr : &cfg.stars.at(stop.target);
  if (!star) {
    pose.target_n =
        target_angles_from_centre(stop.vehicle, pose.attitude, lever, targets.at(stop.target))
            .azel();
  } else {
    sky.utc = {std::floor(stop.jd - 0.5) + 0.5, stop.jd - (std::floor(stop.jd - 0.5) + 0.5)};
    sky.site = stop.vehicle;
    sky.weather = standard_atmosphere(stop.vehicle.h_m);
    pose.target_n = observe_star(*star, sky).azel();
  }
  Sighting s = simulate_sighting(cfg.truth, pose, sight_noise, rng, id);
  s.vehicle_position = noisy(stop.vehicle);
  if (star) {
    sky.site = *s.vehicle_position;
    sky.weather = standard_atmosphere(sky.site.h_m);
    s.target_n = observe_star(*star, sky).azel();
    s.target_source = TargetSource::star;
  } else {
    s.target_position = noisy(targets[stop.target]);
    // The sightings know the lever arm (a surveyed one), with the measured attitude.
    const TargetAngles measured =
        target_angles_from_centre(*s.vehicle_position, s.attitude, lever, *s.target_position);
    s.target_n = measured.azel();
    s.range_m = measured.range_m;
    s.target_source = TargetSource::positions;
  }
  d.sightings.push_back(std::move(s));
  d.true_targets.push_back(pose.target_n);
  d.stops.push_back(stop);
}

SimulatedDrive simulate_drive(const CampaignConfig& cfg, int count,
                              const std::vector<GeodeticPosition>& targets, std::mt19937_64& rng,
                              const std::string& prefix) {
  const GeographicLib::LocalCartesian enu(cfg.site.lat_deg, cfg.site.lon_deg, cfg.site.h_m);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  SimulatedDrive d;
  const double t0 = cfg.stars.empty() ? 0.0 : [&] {
    const UtcTime t = parse_utc(cfg.night_start_utc);
    return t.jd1 + t.jd2;
  }();
  for (int k = 0; k < count; ++k) {
    CampaignStop stop;
    const double x = cfg.vehicle_move_m * u(rng), y = cfg.vehicle_move_m * u(rng), z = 2.0 * u(rng);
    enu.Reverse(x, y, z, stop.vehicle.lat_deg, stop.vehicle.lon_deg, stop.vehicle.h_m);
    stop.attitude.heading_deg = wrap_0_360_deg(360.0 * k / count + 25.0 * u(rng));
    stop.attitude.pitch_deg = cfg.tilt_deg * u(rng);
    stop.attitude.roll_deg = cfg.tilt_deg * u(rng);
    if (cfg.stars.empty()) {
      stop.target = static_cast<std::size_t>(k) % targets.size();
    } else {
      // The quasi-JD's fraction never crosses a leap second here: campaigns
      // last hours, and a leap second would only shift the time by 1 s.
      stop.jd = t0 + cfg.night_duration_s * k / count / 86400.0;
      ObservingConditions sky;
      sky.utc = {std::floor(stop.jd - 0.5) + 0.5, stop.jd - (std::floor(stop.jd - 0.5) + 0.5)};
      sky.site = stop.vehicle;
      sky.weather = standard_atmosphere(stop.vehicle.h_m);
      bool found = false;
      for (std::size_t j = 0; j < cfg.stars.size() && !found; ++j) {
        const std::size_t idx = (static_cast<std::size_t>(k) + j) % cfg.stars.size();
        if (observe_star(cfg.stars[idx], sky).azel().el_deg >= cfg.min_star_el_deg)
          stop.target = idx, found = true;
      }
      if (!found)
        throw InputError("campaign: no star above " + format_fixed(cfg.min_star_el_deg, 1) +
                         "° at sighting " + std::to_string(k + 1));
    }
    measure_stop(cfg, stop, targets, rng, prefix + std::to_string(k + 1), d);
  }
  return d;
}

}  // namespace

CampaignConfig campaign_config_from_json(const json& j, const JsonChecker& in) {
  if (!j.is_object())
    throw InputError(in.source(), 1, 1, "a campaign description must be a JSON object");
  in.expect_keys(j, "",
                 {"comment", "seed", "truth", "noise", "site", "targets", "stars",
                  "night_start_utc", "night_duration_s", "min_star_el_deg", "sightings",
                  "verification", "tilt_deg", "vehicle_move_m", "level"});
  CampaignConfig c;
  c.seed = static_cast<unsigned>(
      in.integer(j, "", "seed", c.seed, 0, std::numeric_limits<std::uint32_t>::max()));
  const json t = in.object(j, "", "truth");
  in.expect_keys(t, "/truth", {"alpha_deg", "beta_deg", "gamma_deg", "mount", "lever_arm_i_m"});
  c.truth.T_i_t =
      euler_to_matrix({deg_to_rad(in.number(t, "/truth", "alpha_deg", -1.088, -360, 360)),
                       deg_to_rad(in.number(t, "/truth", "beta_deg", 0.186, -90, 90)),
                       deg_to_rad(in.number(t, "/truth", "gamma_deg", -0.051, -90, 90))});
  if (t.contains("lever_arm_i_m")) {
    const json& l = t["lever_arm_i_m"];
    const std::string at = "/truth/lever_arm_i_m";
    if (!l.is_array() || l.size() != 3 || !l[0].is_number() || !l[1].is_number() ||
        !l[2].is_number())
      in.fail(at, "'lever_arm_i_m' must be an array of 3 numbers");
    c.truth.lever_arm_i_m = {l[0].get<double>(), l[1].get<double>(), l[2].get<double>()};
    // The same bound as a calibration's arm: finite, at most 1000 m long.
    if (!c.truth.lever_arm_i_m.allFinite() || c.truth.lever_arm_i_m.norm() > 1000.0) {
      std::ostringstream len;
      len << c.truth.lever_arm_i_m.norm();
      in.fail(at, "'lever_arm_i_m': length " + len.str() + " m is outside [0, 1000]");
    }
  }
  const json tm = in.object(t, "/truth", "mount");
  std::vector<std::string> mount_keys;
  for (int k = 0; k < kMountTermCount; ++k)
    mount_keys.push_back(std::string(mount_term_name(static_cast<MountTerm>(k))) + "_deg");
  for (const auto& [key, value] : tm.items()) {
    if (std::find(mount_keys.begin(), mount_keys.end(), key) != mount_keys.end()) continue;
    std::string hint;
    hint = closest_key(key, mount_keys);
    in.fail("/truth/mount/" + key, "unknown key '" + key + "' in 'truth/mount'" +
                                       (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
  }
  // Axis errors of a real turntable are arc minutes; 10° is far beyond.
  for (int k = 0; k < kMountTermCount; ++k)
    c.truth.mount.term_rad[k] = deg_to_rad(
        in.number(tm, "/truth/mount", mount_keys[static_cast<std::size_t>(k)], 0, -10, 10));
  c.noise = noise_model_from_json(in.object(j, "", "noise"), in, "/noise");
  const json site = in.object(j, "", "site");
  in.expect_keys(site, "/site", {"lat_deg", "lon_deg", "h_m"});
  c.site = {in.number(site, "/site", "lat_deg", c.site.lat_deg, -90, 90),
            in.number(site, "/site", "lon_deg", c.site.lon_deg, -540, 540),
            in.number(site, "/site", "h_m", c.site.h_m, kMinHeightM, kMaxHeightM)};
  if (j.contains("targets")) {
    if (!j["targets"].is_array() || j["targets"].empty())
      in.fail("/targets", "'targets' must be a non-empty array");
    c.targets.clear();
    for (std::size_t k = 0; k < j["targets"].size(); ++k) {
      const json& tj = j["targets"][k];
      const std::string at = "/targets/" + std::to_string(k);
      if (!tj.is_object()) in.fail("/targets", "'targets' must hold objects");
      in.expect_keys(tj, at, {"az_deg", "range_m", "dh_m"});
      c.targets.push_back({in.number(tj, at, "az_deg", 0, -360, 720),
                           in.number(tj, at, "range_m", 10000, 1, 2e7),
                           in.number(tj, at, "dh_m", 0, -1e5, 1e6)});
    }
  }
  if (j.contains("stars")) {
    if (!j["stars"].is_array() || j["stars"].empty())
      in.fail("/stars", "'stars' must be a non-empty array");
    for (std::size_t k = 0; k < j["stars"].size(); ++k) {
      const json& sj = j["stars"][k];
      const std::string at = "/stars/" + std::to_string(k);
      if (!sj.is_object()) in.fail("/stars", "'stars' must hold objects");
      in.expect_keys(
          sj, at, {"ra_deg", "dec_deg", "pm_ra_mas_yr", "pm_dec_mas_yr", "parallax_mas", "epoch"});
      // The ranges observe_star() accepts (src/celestial.cpp).
      c.stars.push_back({in.number(sj, at, "ra_deg", 0, -360, 720),
                         in.number(sj, at, "dec_deg", 0, -90, 90),
                         in.number(sj, at, "pm_ra_mas_yr", 0, -1e5, 1e5),
                         in.number(sj, at, "pm_dec_mas_yr", 0, -1e5, 1e5),
                         in.number(sj, at, "parallax_mas", 0, 0, 1000),
                         in.number(sj, at, "epoch", 2000.0, 1000, 3000)});
    }
  }
  // The night's keys are checked even without stars: a typo or a bad value
  // should not pass unnoticed because it is unused.
  if (j.contains("night_start_utc")) {
    if (!j["night_start_utc"].is_string())
      in.fail("/night_start_utc", "'night_start_utc' must be an ISO 8601 string");
    c.night_start_utc = j["night_start_utc"].get<std::string>();
    try {
      parse_utc(c.night_start_utc);
    } catch (const InputError& e) {
      in.fail("/night_start_utc", std::string("'night_start_utc': ") + e.what());
    }
  }
  c.night_duration_s = in.number(j, "", "night_duration_s", c.night_duration_s, 0, 1e6);
  c.min_star_el_deg = in.number(j, "", "min_star_el_deg", c.min_star_el_deg, -90, 90);
  c.sightings = static_cast<int>(in.integer(j, "", "sightings", c.sightings, 1, 10000000));
  c.verification = static_cast<int>(in.integer(j, "", "verification", c.verification, 1, 10000000));
  c.tilt_deg = in.number(j, "", "tilt_deg", c.tilt_deg, 0, 90);
  c.vehicle_move_m = in.number(j, "", "vehicle_move_m", c.vehicle_move_m, 0, 1e5);
  const json lv = in.object(j, "", "level");
  in.expect_keys(
      lv, "/level",
      {"digit_mm_per_m", "ins_heading_deg", "ins_pitch_deg", "ins_roll_deg", "encoder_el_deg"});
  // digit_mm_per_m > 0: a level of zero resolution would divide by zero.
  c.level.digit_mm_per_m =
      in.number(lv, "/level", "digit_mm_per_m", c.level.digit_mm_per_m, 1e-6, 100);
  c.level_attitude = {
      in.number(lv, "/level", "ins_heading_deg", c.level_attitude.heading_deg, -360, 720),
      in.number(lv, "/level", "ins_pitch_deg", c.level_attitude.pitch_deg, -90, 90),
      in.number(lv, "/level", "ins_roll_deg", c.level_attitude.roll_deg, -90, 90)};
  c.level_encoder_el_deg = in.number(lv, "/level", "encoder_el_deg", 0.0, -90, 90);
  return c;
}

CampaignConfig campaign_config_from_json(const json& j, const std::string& source) {
  return campaign_config_from_json(j, JsonChecker(source, {}));
}

CampaignConfig read_campaign_config(const std::optional<std::string>& path) {
  if (!path) return campaign_config_from_json(json::object(), "defaults");
  JsonKeyPositions positions;
  const json j = read_json_file(*path, &positions);
  return campaign_config_from_json(j, JsonChecker(*path, std::move(positions)));
}

std::vector<GeodeticPosition> campaign_target_positions(const CampaignConfig& cfg) {
  const auto& geod = GeographicLib::Geodesic::WGS84();
  std::vector<GeodeticPosition> targets;
  for (const auto& t : cfg.targets) {
    GeodeticPosition p;
    geod.Direct(cfg.site.lat_deg, cfg.site.lon_deg, t.az_deg, t.range_m, p.lat_deg, p.lon_deg);
    p.h_m = cfg.site.h_m + t.dh_m;
    targets.push_back(p);
  }
  return targets;
}

SimulatedDrive simulate_stops(const CampaignConfig& cfg, const std::vector<CampaignStop>& stops,
                              unsigned seed, const std::string& prefix) {
  std::mt19937_64 rng(seed);
  const std::vector<GeodeticPosition> targets = campaign_target_positions(cfg);
  SimulatedDrive d;
  for (std::size_t k = 0; k < stops.size(); ++k) {
    const std::size_t n = cfg.stars.empty() ? targets.size() : cfg.stars.size();
    if (stops[k].target >= n)
      throw InputError("campaign stop " + std::to_string(k + 1) + ": target " +
                       std::to_string(stops[k].target + 1) + " of " + std::to_string(n));
    measure_stop(cfg, stops[k], targets, rng, prefix + std::to_string(k + 1), d);
  }
  return d;
}

Campaign simulate_campaign(const CampaignConfig& cfg, unsigned seed) {
  std::mt19937_64 rng(seed);
  Campaign c;
  const LevelReadings lr = simulate_level_readings(cfg.truth.T_n_t(cfg.level_attitude),
                                                   cfg.truth.mount, cfg.level_encoder_el_deg);
  c.level_digits = {cfg.level.to_digits(lr.az0_deg), cfg.level.to_digits(lr.az180_deg),
                    cfg.level.to_digits(lr.az90_deg)};
  std::normal_distribution<double> g(0.0, 1.0);
  c.ins_pitch_deg = cfg.level_attitude.pitch_deg + cfg.noise.pitch_deg * g(rng);
  c.ins_roll_deg = cfg.level_attitude.roll_deg + cfg.noise.roll_deg * g(rng);

  const std::vector<GeodeticPosition> targets = campaign_target_positions(cfg);
  c.calibration = simulate_drive(cfg, cfg.sightings, targets, rng, "s");
  c.verification = simulate_drive(cfg, cfg.verification, targets, rng, "v");
  return c;
}

CoarseInput coarse_input(const CampaignConfig& cfg, const Campaign& c) {
  auto deg = [&](double digits) { return cfg.level.to_deg(digits, LevelUnit::digits, "level"); };
  return {{deg(c.level_digits[0]), deg(c.level_digits[1]), deg(c.level_digits[2])},
          c.ins_pitch_deg,
          c.ins_roll_deg,
          cfg.level_encoder_el_deg};
}

std::vector<CampaignStop> road_site_stops(const CampaignConfig& cfg, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<CampaignStop> out;
  for (int k = 0; k < 72; ++k) {
    CampaignStop s;
    const bool turnout = k % 6 == 5;
    s.vehicle = {cfg.site.lat_deg + 0.0002 * k, cfg.site.lon_deg + 0.0002 * k, cfg.site.h_m};
    s.attitude.heading_deg = turnout ? 30.0 * (k / 6) + 10.0 * u(rng) : 35.0 + 15.0 * u(rng);
    const double tilt = turnout ? 2.5 : 0.3;
    s.attitude.pitch_deg = tilt * u(rng);
    s.attitude.roll_deg = tilt * u(rng);
    s.target = static_cast<std::size_t>(k) % cfg.targets.size();
    out.push_back(s);
  }
  return out;
}

namespace {

/// The number of a plan cell within [lo, hi], else an error at the cell: a
/// hand-edited plan is held to the ranges of the sightings reader, since the
/// campaign simulated from it is read by fine.
double plan_number(const CsvReader& r, const CsvRow& row, std::size_t col, double lo, double hi) {
  return r.number_in(row, col, lo, hi);
}

}  // namespace

PlanStops plan_stops_from_csv(std::istream& in, const std::string& source,
                              const CampaignConfig& cfg) {
  CsvReader r(in, source);
  if (!cfg.stars.empty())
    r.fail_header(CsvReader::kNoColumn,
                  "a plan of a star campaign cannot be simulated from its rows (they give no "
                  "target position); simulate the config itself");
  const char* names[] = {"role",            "ins_heading_deg", "ins_pitch_deg",  "ins_roll_deg",
                         "vehicle_lat_deg", "vehicle_lon_deg", "vehicle_h_m",    "target_lat_deg",
                         "target_lon_deg",  "target_h_m"};
  std::array<std::size_t, 10> col{};
  for (std::size_t k = 0; k < col.size(); ++k) {
    const auto c = r.find(names[k]);
    if (!c) r.fail_header(CsvReader::kNoColumn, std::string("missing column '") + names[k] + "'");
    col[k] = *c;
  }
  const auto order_col = r.find("order");
  const std::vector<GeodeticPosition> targets = campaign_target_positions(cfg);
  const GeographicLib::Geocentric& earth = GeographicLib::Geocentric::WGS84();
  std::vector<std::pair<double, CampaignStop>> cal;
  std::set<double> orders;
  PlanStops out;
  CsvRow row;
  while (r.next(row)) {
    const std::string& role = row.fields[col[0]];
    if (role != "calibration" && role != "verification")
      r.fail(row, col[0], "role must be 'calibration' or 'verification', got '" + role + "'");
    CampaignStop s;
    // The ranges of the sightings reader: heading like an azimuth.
    s.attitude = {plan_number(r, row, col[1], -360, 720), plan_number(r, row, col[2], -90, 90),
                  plan_number(r, row, col[3], -180, 180)};
    s.vehicle = {plan_number(r, row, col[4], -90, 90), plan_number(r, row, col[5], -540, 540),
                 plan_number(r, row, col[6], kMinHeightM, kMaxHeightM)};
    const GeodeticPosition t{plan_number(r, row, col[7], -90, 90),
                             plan_number(r, row, col[8], -540, 540),
                             plan_number(r, row, col[9], kMinHeightM, kMaxHeightM)};
    double x = 0, y = 0, z = 0, best = std::numeric_limits<double>::infinity();
    earth.Forward(t.lat_deg, t.lon_deg, t.h_m, x, y, z);
    for (std::size_t k = 0; k < targets.size(); ++k) {
      double a = 0, b = 0, c = 0;
      earth.Forward(targets[k].lat_deg, targets[k].lon_deg, targets[k].h_m, a, b, c);
      const double d = std::hypot(a - x, b - y, c - z);
      if (d < best) best = d, s.target = k;
    }
    if (!(best <= 1.0))
      r.fail(row, col[7], "no target of the config within 1 m of this one (nearest " +
                              format_fixed(best, 1) + " m): the plan is of another config");
    if (role == "verification") {
      out.verification.push_back(s);
    } else if (!order_col) {
      cal.emplace_back(static_cast<double>(cal.size()), s);
    } else if (const auto ord = r.optional_number(row, *order_col)) {
      // tcal plan numbers the chosen stops 1, 2, ...: a fraction, a
      // number below 1 or a repeated order has no place in that sequence.
      if (!(*ord >= 1 && *ord <= 1e9 && *ord == std::floor(*ord)))
        r.fail(row, *order_col,
               "column 'order': expected a stop number (1, 2, ...), got '" +
                   row.fields[*order_col] + "'");
      if (!orders.insert(*ord).second)
        r.fail(row, *order_col,
               "column 'order': stop " + row.fields[*order_col] + " is already taken");
      cal.emplace_back(*ord, s);
    }
  }
  std::stable_sort(cal.begin(), cal.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [o, s] : cal) out.calibration.push_back(s);
  if (out.calibration.empty())
    r.fail_header(CsvReader::kNoColumn, "the plan has no calibration stop to simulate");
  return out;
}

}  // namespace tcal
