// tcal simulate: a whole calibration campaign from a described truth, to files.
#include <fmt/format.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <vector>

#include "cli_common.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/campaign.hpp"
#include "tcal/drive_log.hpp"
#include "tcal/error.hpp"
#include "tcal/version.hpp"

namespace tcal::cli {
namespace {

void write_drive(OutputFile& out, const SimulatedDrive& d) {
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
}

}  // namespace

void register_simulate(CLI::App& app, Action& action) {
  struct Opts {
    std::optional<std::string> config;
    std::string out_dir;
    std::optional<unsigned> seed;
    std::optional<std::string> logs;
    double latency_s = 0.02;
    bool exact_logs = false;
    std::optional<std::string> plan;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "simulate",
      "simulate a campaign (level session, calibration sightings, verification drive, truth) "
      "from a config JSON (docs/simulate.md)");
  cmd->add_option("--config", o->config, "campaign description (defaults for every key)");
  cmd->add_option("-o,--output-dir", o->out_dir, "folder to write the campaign into")->required();
  cmd->add_option("--seed", o->seed, "random seed (overrides the config's)")
      ->check(whole_in(0, std::numeric_limits<std::uint32_t>::max()));
  cmd->add_option("--logs", o->logs,
                  "also write the raw logs of a 120 s drive (drive_ins.nmea or drive_ins.log, "
                  "drive_turntable.csv) for `tcal sightings` (docs/logs.md)")
      ->check(CLI::IsMember({"nmea", "novatel"}));
  cmd->add_option("--plan", o->plan,
                  "PLAN.csv of `tcal plan`: simulate its calibration stops (the chosen ones, in "
                  "order) and its verification rows instead of the config's random stops");
  cmd->add_flag("--exact-logs", o->exact_logs,
               "with --logs: no sensor errors in the logs (default: the config's noise model, "
               "INS and tracker errors correlated in time; docs/logs.md)");
  cmd->add_option("--latency", o->latency_s,
                  "with --logs: INS time minus turntable time, s (default 0.02)")
      ->check(finite_in(-1.0, 1.0));
  cmd->callback([o, &action] {
    action = [o] {
      const CampaignConfig cfg = read_campaign_config(o->config);
      const unsigned seed = o->seed.value_or(cfg.seed);
      Campaign c = simulate_campaign(cfg, seed);
      if (o->plan) {
        // The plan's stops instead of the config's random ones (SPEC 5.4).
        const auto in = open_input(*o->plan);
        const PlanStops stops = plan_stops_from_csv(*in, *o->plan, cfg);
        c.calibration = simulate_stops(cfg, stops.calibration, seed, "s");
        if (!stops.verification.empty())
          c.verification = simulate_stops(cfg, stops.verification, seed + 1, "v");
      }
      // Never write a campaign that tcal itself would refuse: the level
      // session must fit the level's display range (coarse checks it).
      try {
        coarse_input(cfg, c);
      } catch (const InputError& e) {
        throw InputError(
            o->config.value_or("defaults"), 0, 0,
            std::string("the simulated level session does not fit the level: ") + e.what());
      }
      std::filesystem::create_directories(o->out_dir);
      const std::string dir = o->out_dir + "/";
      // All or nothing: the four files are written and fsynced as
      // temporaries, and only when every one succeeded are they renamed over
      // the old campaign (a failed write leaves the old files as they were).
      OutputFile level(dir + "level.args"), sightings(dir + "sightings.csv"),
          verify(dir + "verify.csv"), truth_file(dir + "truth.json");
      level.stream() << fmt::format(
          "--level-unit digits --level-digit {} --level-az0 {:.0f} --level-az180 {:.0f} "
          "--level-az90 {:.0f} --ins-pitch {:.4f} --ins-roll {:.4f} --encoder-el {:.4f}\n",
          cfg.level.digit_mm_per_m, c.level_digits[0], c.level_digits[1], c.level_digits[2],
          c.ins_pitch_deg, c.ins_roll_deg, cfg.level_encoder_el_deg);
      write_drive(sightings, c.calibration);
      write_drive(verify, c.verification);
      Calibration truth = cfg.truth;
      truth.extra["provenance"] = {{"tool", std::string("tcal ") + kVersion},
                                   {"command", "simulate"},
                                   {"seed", seed},
                                   {"note", "the truth the campaign was simulated from"}};
      truth.extra["noise_model"] = to_json(cfg.noise);
      truth_file.stream() << calibration_to_json(truth);
      // The raw logs, when asked for, join the same all-or-nothing commit.
      std::optional<OutputFile> ins_file, tt_file;
      std::optional<DriveLogCounts> n;
      DriveLogConfig d;
      const std::string ins = dir + (o->logs == "nmea" ? "drive_ins.nmea" : "drive_ins.log");
      std::vector<OutputFile*> files = {&level, &sightings, &verify, &truth_file};
      if (o->logs) {
        d.format = *o->logs == "nmea" ? InsLogFormat::nmea : InsLogFormat::novatel;
        d.latency_s = o->latency_s;
        d.seed = seed;
        // The campaign's sensors, as a vehicle's logs carry them.
        d.sensor_noise = !o->exact_logs;
        d.noise = cfg.noise;
        ins_file.emplace(ins);
        tt_file.emplace(dir + "drive_turntable.csv");
        n = write_drive_logs(d, cfg.truth.T_i_t, ins_file->stream(), tt_file->stream());
        files.push_back(&*ins_file);
        files.push_back(&*tt_file);
      }
      commit_all(files);
      std::cout << "wrote " << dir << "{level.args, sightings.csv, verify.csv, truth.json}\n";
      if (n)
        std::cout << fmt::format(
            "wrote {} ({} lines, {} dropped, {} corrupt, {} in an outage) and "
            "{}drive_turntable.csv ({} rows, {} cut short, {} unlocked); latency {} s\n",
            ins, n->ins_lines, n->ins_dropped, n->ins_corrupt, n->ins_outage, dir, n->tt_rows,
            n->tt_corrupt, n->tt_unlocked, d.latency_s);
      return 0;
    };
  });
}

}  // namespace tcal::cli
