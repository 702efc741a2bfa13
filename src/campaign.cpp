#include "tcal/campaign.hpp"

#include <GeographicLib/Geodesic.hpp>
#include <GeographicLib/LocalCartesian.hpp>

#include <cmath>
#include <random>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/json_file.hpp"
#include "tcal/lever_arm.hpp"
#include "tcal/simulate.hpp"

namespace tcal {
namespace {

using json = nlohmann::json;

double num(const json& j, const char* key, double def, const std::string& source) {
  if (!j.contains(key)) return def;
  if (!j[key].is_number())
    throw InputError(source, 0, 0, std::string("'") + key + "' must be a number");
  return j[key].get<double>();
}

json object_at(const json& j, const char* key, const std::string& source) {
  if (!j.contains(key)) return json::object();
  if (!j[key].is_object()) throw InputError(source, 0, 0, std::string("'") + key + "' must be an object");
  return j[key];
}

SimulatedDrive simulate_drive(const CampaignConfig& cfg, int count,
                              const std::vector<GeodeticPosition>& targets, std::mt19937_64& rng,
                              const std::string& prefix) {
  const GeographicLib::LocalCartesian enu(cfg.site.lat_deg, cfg.site.lon_deg, cfg.site.h_m);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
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
  SimulatedDrive d;
  const Eigen::Vector3d& lever = cfg.truth.lever_arm_i_m;
  const double t0 = cfg.stars.empty() ? 0.0 : [&] {
    const UtcTime t = parse_utc(cfg.night_start_utc);
    return t.jd1 + t.jd2;
  }();
  for (int k = 0; k < count; ++k) {
    GeodeticPosition veh;
    const double x = cfg.vehicle_move_m * u(rng), y = cfg.vehicle_move_m * u(rng), z = 2.0 * u(rng);
    enu.Reverse(x, y, z, veh.lat_deg, veh.lon_deg, veh.h_m);
    TruePose pose;
    pose.attitude.heading_deg = wrap_0_360_deg(360.0 * k / count + 25.0 * u(rng));
    pose.attitude.pitch_deg = cfg.tilt_deg * u(rng);
    pose.attitude.roll_deg = cfg.tilt_deg * u(rng);
    const GeodeticPosition& tg = targets[static_cast<std::size_t>(k) % targets.size()];
    ObservingConditions sky;
    const Star* star = nullptr;
    if (cfg.stars.empty()) {
      pose.target_n = target_angles_from_centre(veh, pose.attitude, lever, tg).azel();
    } else {
      // The quasi-JD's fraction never crosses a leap second here: campaigns
      // last hours, and a leap second would only shift the time by 1 s.
      const double jd = t0 + cfg.night_duration_s * k / count / 86400.0;
      sky.utc = {std::floor(jd - 0.5) + 0.5, jd - (std::floor(jd - 0.5) + 0.5)};
      sky.site = veh;
      sky.weather = standard_atmosphere(veh.h_m);
      for (std::size_t j = 0; j < cfg.stars.size() && !star; ++j) {
        const Star& cand = cfg.stars[(k + j) % cfg.stars.size()];
        const AzElDeg p = observe_star(cand, sky).azel();
        if (p.el_deg >= cfg.min_star_el_deg) star = &cand, pose.target_n = p;
      }
      if (!star)
        throw InputError("campaign: no star above " + format_fixed(cfg.min_star_el_deg, 1) +
                         "° at sighting " + std::to_string(k + 1));
    }
    Sighting s = simulate_sighting(cfg.truth, pose, sight_noise, rng, prefix + std::to_string(k + 1));
    s.vehicle_position = noisy(veh);
    if (star) {
      sky.site = *s.vehicle_position;
      sky.weather = standard_atmosphere(sky.site.h_m);
      s.target_n = observe_star(*star, sky).azel();
      s.target_source = TargetSource::star;
    } else {
      s.target_position = noisy(tg);
      // The sightings know the lever arm (a surveyed one), with the measured attitude.
      const TargetAngles measured =
          target_angles_from_centre(*s.vehicle_position, s.attitude, lever, *s.target_position);
      s.target_n = measured.azel();
      s.range_m = measured.range_m;
      s.target_source = TargetSource::positions;
    }
    d.sightings.push_back(std::move(s));
    d.true_targets.push_back(pose.target_n);
  }
  return d;
}

}  // namespace

CampaignConfig campaign_config_from_json(const json& j, const std::string& source) {
  if (!j.is_object()) throw InputError(source, 0, 0, "a campaign description must be a JSON object");
  CampaignConfig c;
  c.seed = static_cast<unsigned>(num(j, "seed", 1, source));
  const json t = object_at(j, "truth", source);
  c.truth.T_i_t = euler_to_matrix({deg_to_rad(num(t, "alpha_deg", -1.088, source)),
                                   deg_to_rad(num(t, "beta_deg", 0.186, source)),
                                   deg_to_rad(num(t, "gamma_deg", -0.051, source))});
  if (t.contains("lever_arm_i_m")) {
    const json& l = t["lever_arm_i_m"];
    if (!l.is_array() || l.size() != 3 || !l[0].is_number() || !l[1].is_number() ||
        !l[2].is_number())
      throw InputError(source, 0, 0, "'truth.lever_arm_i_m' must be an array of 3 numbers");
    c.truth.lever_arm_i_m = {l[0].get<double>(), l[1].get<double>(), l[2].get<double>()};
    validate_lever_arm(c.truth.lever_arm_i_m, source + ": truth.lever_arm_i_m");
  }
  const json tm = object_at(t, "mount", source);
  for (int k = 0; k < kMountTermCount; ++k) {
    const std::string key = std::string(mount_term_name(static_cast<MountTerm>(k))) + "_deg";
    c.truth.mount.term_rad[k] = deg_to_rad(num(tm, key.c_str(), 0, source));
  }
  c.noise = noise_model_from_json(object_at(j, "noise", source), source);
  const json site = object_at(j, "site", source);
  c.site = {num(site, "lat_deg", c.site.lat_deg, source), num(site, "lon_deg", c.site.lon_deg, source),
            num(site, "h_m", c.site.h_m, source)};
  validate_position(c.site, source + ": site");
  if (j.contains("targets")) {
    if (!j["targets"].is_array() || j["targets"].empty())
      throw InputError(source, 0, 0, "'targets' must be a non-empty array");
    c.targets.clear();
    for (const auto& tj : j["targets"])
      c.targets.push_back({num(tj, "az_deg", 0, source), num(tj, "range_m", 10000, source),
                           num(tj, "dh_m", 0, source)});
  }
  if (j.contains("stars")) {
    if (!j["stars"].is_array() || j["stars"].empty())
      throw InputError(source, 0, 0, "'stars' must be a non-empty array");
    for (const auto& sj : j["stars"]) {
      if (!sj.is_object()) throw InputError(source, 0, 0, "'stars' must hold objects");
      c.stars.push_back({num(sj, "ra_deg", 0, source), num(sj, "dec_deg", 0, source),
                         num(sj, "pm_ra_mas_yr", 0, source), num(sj, "pm_dec_mas_yr", 0, source),
                         num(sj, "parallax_mas", 0, source), num(sj, "epoch", 2000.0, source)});
    }
    if (j.contains("night_start_utc")) {
      if (!j["night_start_utc"].is_string())
        throw InputError(source, 0, 0, "'night_start_utc' must be an ISO 8601 string");
      c.night_start_utc = j["night_start_utc"].get<std::string>();
      try {
        parse_utc(c.night_start_utc);
      } catch (const InputError& e) {
        throw InputError(source, 0, 0, std::string("'night_start_utc': ") + e.what());
      }
    }
    c.night_duration_s = num(j, "night_duration_s", c.night_duration_s, source);
    c.min_star_el_deg = num(j, "min_star_el_deg", c.min_star_el_deg, source);
  }
  c.sightings = static_cast<int>(num(j, "sightings", c.sightings, source));
  c.verification = static_cast<int>(num(j, "verification", c.verification, source));
  if (c.sightings < 1 || c.verification < 1 || c.sightings > 10000000 || c.verification > 10000000)
    throw InputError(source, 0, 0, "'sightings' and 'verification' must be within 1..10^7");
  c.tilt_deg = num(j, "tilt_deg", c.tilt_deg, source);
  c.vehicle_move_m = num(j, "vehicle_move_m", c.vehicle_move_m, source);
  const json lv = object_at(j, "level", source);
  c.level.digit_mm_per_m = num(lv, "digit_mm_per_m", c.level.digit_mm_per_m, source);
  c.level_attitude = {num(lv, "ins_heading_deg", c.level_attitude.heading_deg, source),
                      num(lv, "ins_pitch_deg", c.level_attitude.pitch_deg, source),
                      num(lv, "ins_roll_deg", c.level_attitude.roll_deg, source)};
  c.level_encoder_el_deg = num(lv, "encoder_el_deg", 0.0, source);
  return c;
}

CampaignConfig read_campaign_config(const std::optional<std::string>& path) {
  return path ? campaign_config_from_json(read_json_file(*path), *path)
              : campaign_config_from_json(json::object(), "defaults");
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

  const auto& geod = GeographicLib::Geodesic::WGS84();
  std::vector<GeodeticPosition> targets;
  for (const auto& t : cfg.targets) {
    GeodeticPosition p;
    geod.Direct(cfg.site.lat_deg, cfg.site.lon_deg, t.az_deg, t.range_m, p.lat_deg, p.lon_deg);
    p.h_m = cfg.site.h_m + t.dh_m;
    targets.push_back(p);
  }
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

}  // namespace tcal
