// tcal verify: the paper's Table 1 (drive verification) for any data set.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <optional>

#include "cli_common.hpp"
#include "tcal/angle.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/pointing.hpp"
#include "tcal/sightings.hpp"

namespace tcal::cli {

void register_verify(CLI::App& app, Action& action) {
  struct Opts {
    std::string calibration, input;
    std::optional<std::string> csv;
    std::optional<double> threshold;
    std::optional<std::string> lever_arm;
    double fov = 1.0, refraction_k = 0.0, wavelength_um = kDefaultWavelengthUm;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "verify", "drive verification (paper Table 1): display values against true target angles");
  cmd->add_option("--calibration,-c", o->calibration, "calibration JSON (coarse or fine)")
      ->required();
  cmd->add_option("SIGHTINGS.csv", o->input, "sightings with encoder readings and known targets")
      ->required();
  cmd->add_option("--fov", o->fov, "field of view of the tracker, deg")
      ->check(positive_up_to(180))
      ->capture_default_str();
  cmd->add_option("--threshold", o->threshold,
                  "pass when every total error is at most this, deg (default: half the FOV)")
      ->check(positive_up_to(180));
  cmd->add_option("--csv", o->csv, "also write the table as CSV to this file");
  add_refraction_option(*cmd, o->refraction_k);
  add_lever_arm_option(*cmd, o->lever_arm, "the calibration's lever_arm_i_m");
  add_wavelength_option(*cmd, o->wavelength_um);
  cmd->callback([o, &action] {
    action = [o] {
      const Calibration cal = read_calibration(o->calibration);
      SightingRequirements req{true, true, o->refraction_k};
      req.lever_arm_i_m = lever_arm_from(o->lever_arm, cal.lever_arm_i_m);
      req.wavelength_um = o->wavelength_um;
      const auto s = read_sightings(o->input, req);
      std::size_t dubious = 0;
      for (const auto& x : s) dubious += x.time_dubious;
      warn_dubious_time(dubious);
      const double half = o->fov / 2, thr = o->threshold.value_or(half);
      // The table is for people: with the CSV on standard output it goes to
      // standard error, so that the CSV reaches its reader alone.
      std::vector<NamedOutput> outputs;
      if (o->csv) outputs.push_back({"--csv", *o->csv});
      std::ostream& table = human_stream(outputs);
      std::optional<Output> csv_out;
      std::optional<CsvWriter> csv;
      if (o->csv) {
        csv_out.emplace(*o->csv);
        csv.emplace(csv_out->stream());
        csv->write_row({"id", "ins_heading_deg", "ins_pitch_deg", "ins_roll_deg", "display_az_deg",
                        "display_el_deg", "target_az_deg", "target_el_deg", "error_az_deg",
                        "error_el_deg", "error_deg", "in_fov", "pass"});
      }
      table << fmt::format("verification of {} ({} calibration) on {}\n", o->calibration,
                           to_string(cal.kind), o->input);
      table << fmt::format(
          "{:>8} {:>9} {:>7} {:>7} | {:>10} {:>8} | {:>10} {:>8} | {:>8} {:>8} {:>8}\n", "row", "H",
          "P", "R", "disp A", "disp E", "true A", "true E", "dA", "dE", "total");
      double sum2 = 0, worst = 0, sum2_az = 0, sum2_el = 0;
      std::size_t inside = 0, passed = 0;
      for (const auto& x : s) {
        const AzElDeg shown = display(cal, attitude_at(x, cal.latency_s), *x.encoder);
        const PointingError e = pointing_error(shown, *x.target_n);
        const bool in_fov =
            std::abs(e.az_deg * std::cos(deg_to_rad(x.target_n->el_deg))) <= half &&
            std::abs(e.el_deg) <= half;
        const bool ok = e.total_deg <= thr;
        inside += in_fov;
        passed += ok;
        sum2 += e.total_deg * e.total_deg;
        sum2_az += e.az_deg * e.az_deg;
        sum2_el += e.el_deg * e.el_deg;
        worst = std::max(worst, e.total_deg);
        table << fmt::format(
            "{:>8} {:>9.3f} {:>7.3f} {:>7.3f} | {:>10.4f} {:>8.4f} | {:>10.4f} {:>8.4f} | "
            "{:>+8.4f} "
            "{:>+8.4f} {:>8.4f} {}\n",
            x.id, x.attitude.heading_deg, x.attitude.pitch_deg, x.attitude.roll_deg, shown.az_deg,
            shown.el_deg, x.target_n->az_deg, x.target_n->el_deg, e.az_deg, e.el_deg, e.total_deg,
            ok ? "pass" : "FAIL");
        if (csv)
          csv->write_row({x.id, format_fixed(x.attitude.heading_deg), format_fixed(x.attitude.pitch_deg),
                          format_fixed(x.attitude.roll_deg), format_fixed(shown.az_deg),
                          format_fixed(shown.el_deg), format_fixed(x.target_n->az_deg),
                          format_fixed(x.target_n->el_deg), format_fixed(e.az_deg),
                          format_fixed(e.el_deg), format_fixed(e.total_deg), in_fov ? "1" : "0",
                          ok ? "1" : "0"});
      }
      const double n = static_cast<double>(s.size());
      const bool pass = passed == s.size();
      table << fmt::format(
          "summary: {} rows, RMS error {:.4f}° (az {:.4f}°, el {:.4f}°), max {:.4f}°, "
          "{:.1f}% inside half the {:.2f}° field of view\n"
          "result: {} (every total error ≤ {:.4f}°: {} of {})\n",
          s.size(), std::sqrt(sum2 / n), std::sqrt(sum2_az / n), std::sqrt(sum2_el / n), worst,
          100.0 * inside / n, o->fov, pass ? "PASS" : "FAIL", thr, passed, s.size());
      if (csv_out) csv_out->commit();
      return pass ? 0 : 1;
    };
  });
}

}  // namespace tcal::cli
