// tcal simulate: a whole calibration campaign from a described truth, to files.
#include <fmt/format.h>

#include <filesystem>
#include <fstream>
#include <iostream>

#include "cli_common.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/campaign.hpp"
#include "tcal/version.hpp"

namespace tcal::cli {
namespace {

void write_drive(const std::string& path, const SimulatedDrive& d) {
  AtomicOutputFile out(path);
  CsvWriter w(out.stream());
  // Star drives carry the stars' observed angles (the sightings know no RA/Dec).
  const bool stars = !d.sightings.empty() && !d.sightings.front().target_position;
  std::vector<std::string> header{"id", "ins_heading_deg", "ins_pitch_deg", "ins_roll_deg",
                                  "encoder_az_deg", "encoder_el_deg", "vehicle_lat_deg",
                                  "vehicle_lon_deg", "vehicle_h_m"};
  if (stars)
    header.insert(header.end(), {"target_az_deg", "target_el_deg"});
  else
    header.insert(header.end(), {"target_lat_deg", "target_lon_deg", "target_h_m"});
  w.write_row(header);
  for (const auto& s : d.sightings) {
    const GeodeticPosition& v = *s.vehicle_position;
    std::vector<std::string> row{
        s.id, format_fixed(s.attitude.heading_deg, 6), format_fixed(s.attitude.pitch_deg, 6),
        format_fixed(s.attitude.roll_deg, 6), format_fixed(s.encoder->az_deg, 6),
        format_fixed(s.encoder->el_deg, 6), format_fixed(v.lat_deg, 9), format_fixed(v.lon_deg, 9),
        format_fixed(v.h_m, 3)};
    if (stars) {
      row.insert(row.end(), {format_fixed(s.target_n->az_deg), format_fixed(s.target_n->el_deg)});
    } else {
      const GeodeticPosition& t = *s.target_position;
      row.insert(row.end(),
                 {format_fixed(t.lat_deg, 9), format_fixed(t.lon_deg, 9), format_fixed(t.h_m, 3)});
    }
    w.write_row(row);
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
      const CampaignConfig cfg = read_campaign_config(o->config);
      const unsigned seed = o->seed.value_or(cfg.seed);
      const Campaign c = simulate_campaign(cfg, seed);
      std::filesystem::create_directories(o->out_dir);
      const std::string dir = o->out_dir + "/";
      write_file_atomically(
          dir + "level.args",
          fmt::format("--level-unit digits --level-digit {} --level-az0 {:.0f} --level-az180 {:.0f} "
                      "--level-az90 {:.0f} --ins-pitch {:.4f} --ins-roll {:.4f} --encoder-el {:.4f}\n",
                      cfg.level.digit_mm_per_m, c.level_digits[0], c.level_digits[1],
                      c.level_digits[2], c.ins_pitch_deg, c.ins_roll_deg, cfg.level_encoder_el_deg));
      write_drive(dir + "sightings.csv", c.calibration);
      write_drive(dir + "verify.csv", c.verification);
      Calibration truth = cfg.truth;
      truth.extra["provenance"] = {{"tool", std::string("tcal ") + kVersion},
                                   {"command", "simulate"},
                                   {"seed", seed},
                                   {"note", "the truth the campaign was simulated from"}};
      truth.extra["noise_model"] = to_json(cfg.noise);
      write_calibration(truth, dir + "truth.json");
      std::cout << "wrote " << dir << "{level.args, sightings.csv, verify.csv, truth.json}\n";
      return 0;
    };
  });
}

}  // namespace tcal::cli
