// tcal simulate: a whole calibration campaign from a described truth.
#include <GeographicLib/Geodesic.hpp>
#include <GeographicLib/LocalCartesian.hpp>
#include <fmt/format.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>

#include "cli_common.hpp"
#include "tcal/angle.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/coarse.hpp"
#include "tcal/error.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/simulate.hpp"
#include "tcal/version.hpp"

namespace tcal::cli {
namespace {

using json = nlohmann::json;

double num(const json& j, const char* key, double def) {
  if (!j.contains(key)) return def;
  if (!j[key].is_number()) throw InputError(std::string("simulate config: '") + key + "' must be a number");
  return j[key].get<double>();
}

/// Writes the sightings of one drive (calibration or verification).
void write_drive(const std::string& path, const Calibration& truth, const NoiseModel& nm,
                 const json& cfg, int count, std::mt19937_64& rng, const std::string& prefix,
                 double tilt) {
  const json site = cfg.value("site", json::object());
  const GeodeticPosition base{num(site, "lat_deg", 43.88), num(site, "lon_deg", 125.35),
                              num(site, "h_m", 220.0)};
  const json targets = cfg.value("targets", json::array({{{"az_deg", 239.712}, {"range_m", 10000.0},
                                                          {"dh_m", -20.0}}}));
  const auto& geod = GeographicLib::Geodesic::WGS84();
  const GeographicLib::LocalCartesian enu(base.lat_deg, base.lon_deg, base.h_m);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  const double move_m = num(cfg, "vehicle_move_m", 300.0);
  std::vector<GeodeticPosition> tpos;
  for (const auto& t : targets) {
    GeodeticPosition p;
    geod.Direct(base.lat_deg, base.lon_deg, num(t, "az_deg", 0), num(t, "range_m", 10000), p.lat_deg,
                p.lon_deg);
    p.h_m = base.h_m + num(t, "dh_m", 0);
    tpos.push_back(p);
  }
  NoiseModel sight_noise = nm;
  sight_noise.target_angle_deg = 0;  // positions carry the target error here
  AtomicOutputFile out(path);
  CsvWriter w(out.stream());
  w.write_row({"id", "ins_heading_deg", "ins_pitch_deg", "ins_roll_deg", "encoder_az_deg",
               "encoder_el_deg", "vehicle_lat_deg", "vehicle_lon_deg", "vehicle_h_m",
               "target_lat_deg", "target_lon_deg", "target_h_m"});
  for (int k = 0; k < count; ++k) {
    GeodeticPosition veh;
    enu.Reverse(move_m * u(rng), move_m * u(rng), 2.0 * u(rng), veh.lat_deg, veh.lon_deg, veh.h_m);
    const GeodeticPosition& tg = tpos[k % tpos.size()];
    const TargetAngles ta = target_angles(veh, tg);
    const TruePose pose{{wrap_0_360_deg(360.0 * k / count + 25.0 * u(rng)), tilt * u(rng),
                         tilt * u(rng)},
                        ta.azel()};
    const Sighting s = simulate_sighting(truth, pose, sight_noise, rng, prefix + std::to_string(k + 1));
    auto noisy = [&](const GeodeticPosition& p) {
      GeodeticPosition q;
      const GeographicLib::LocalCartesian at(p.lat_deg, p.lon_deg, p.h_m);
      at.Reverse(nm.position_m * g(rng), nm.position_m * g(rng), nm.position_m * g(rng), q.lat_deg,
                 q.lon_deg, q.h_m);
      return q;
    };
    const GeodeticPosition vm = noisy(veh), tm = noisy(tg);
    w.write_row({s.id, format_fixed(s.attitude.heading_deg, 6), format_fixed(s.attitude.pitch_deg, 6),
                 format_fixed(s.attitude.roll_deg, 6), format_fixed(s.encoder->az_deg, 6),
                 format_fixed(s.encoder->el_deg, 6), format_fixed(vm.lat_deg, 9),
                 format_fixed(vm.lon_deg, 9), format_fixed(vm.h_m, 3), format_fixed(tm.lat_deg, 9),
                 format_fixed(tm.lon_deg, 9), format_fixed(tm.h_m, 3)});
  }
  out.commit();
}

}  // namespace

void register_simulate(CLI::App& app, Action& action) {
  struct Opts {
    std::optional<std::string> config;
    std::string out_dir;
    std::optional<unsigned> seed;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "simulate",
      "simulate a campaign (level session, calibration sightings, verification drive, truth) "
      "from a config JSON (docs/simulate.md)");
  cmd->add_option("--config", o->config, "campaign description (defaults for every key)");
  cmd->add_option("-o,--output-dir", o->out_dir, "folder to write the campaign into")->required();
  cmd->add_option("--seed", o->seed, "random seed (overrides the config's)");
  cmd->callback([o, &action] {
    action = [o] {
      json cfg = json::object();
      if (o->config) {
        std::ifstream in(*o->config, std::ios::binary);
        if (!in) throw InputError(*o->config, 0, 0, "cannot open file");
        try {
          cfg = json::parse(in);
        } catch (const json::parse_error& e) {
          throw InputError(*o->config, 0, 0, std::string("malformed JSON: ") + e.what());
        }
      }
      const unsigned seed = o->seed.value_or(static_cast<unsigned>(num(cfg, "seed", 1)));
      std::mt19937_64 rng(seed);
      const json t = cfg.value("truth", json::object());
      Calibration truth;
      truth.T_i_t = euler_to_matrix({deg_to_rad(num(t, "alpha_deg", -1.088)),
                                     deg_to_rad(num(t, "beta_deg", 0.186)),
                                     deg_to_rad(num(t, "gamma_deg", -0.051))});
      const json tm = t.value("mount", json::object());
      for (int k = 0; k < kMountTermCount; ++k)
        truth.mount.term_rad[k] = deg_to_rad(
            num(tm, (std::string(mount_term_name(static_cast<MountTerm>(k))) + "_deg").c_str(), 0));
      const NoiseModel nm = noise_model_from_json(cfg.value("noise", json::object()), "simulate config");
      std::filesystem::create_directories(o->out_dir);
      const std::string dir = o->out_dir + "/";

      // Indoor level session at a nearly level attitude.
      const json lv = cfg.value("level", json::object());
      ElectronicLevel level;
      level.digit_mm_per_m = num(lv, "digit_mm_per_m", 0.01);
      const Attitude indoor{num(lv, "ins_heading_deg", 15.0), num(lv, "ins_pitch_deg", 0.12),
                            num(lv, "ins_roll_deg", -0.21)};
      const double enc_el = num(lv, "encoder_el_deg", 0.0);
      const LevelReadings lr = simulate_level_readings(truth.T_n_t(indoor), truth.mount, enc_el);
      std::normal_distribution<double> g(0.0, 1.0);
      write_file_atomically(
          dir + "level.args",
          fmt::format("--level-unit digits --level-digit {} --level-az0 {:.0f} --level-az180 {:.0f} "
                      "--level-az90 {:.0f} --ins-pitch {:.4f} --ins-roll {:.4f} --encoder-el {:.4f}\n",
                      level.digit_mm_per_m, level.to_digits(lr.az0_deg), level.to_digits(lr.az180_deg),
                      level.to_digits(lr.az90_deg), indoor.pitch_deg + nm.pitch_deg * g(rng),
                      indoor.roll_deg + nm.roll_deg * g(rng), enc_el));
      const double tilt = num(cfg, "tilt_deg", 2.5);
      write_drive(dir + "sightings.csv", truth, nm, cfg, static_cast<int>(num(cfg, "sightings", 12)),
                  rng, "s", tilt);
      write_drive(dir + "verify.csv", truth, nm, cfg, static_cast<int>(num(cfg, "verification", 20)),
                  rng, "v", tilt);
      Calibration out = truth;
      out.extra["provenance"] = {{"tool", std::string("tcal ") + kVersion},
                                 {"command", "simulate"},
                                 {"seed", seed},
                                 {"note", "the truth the campaign was simulated from"}};
      out.extra["noise_model"] = to_json(nm);
      write_calibration(out, dir + "truth.json");
      std::cout << "wrote " << dir << "{level.args, sightings.csv, verify.csv, truth.json}\n";
      return 0;
    };
  });
}

}  // namespace tcal::cli
