// tcal check and tcal compare (issue 29, docs/in-service.md): is a stored
// calibration still right? Degrees at the interface (check.hpp).
#include "tcal/check.hpp"

#include <fmt/format.h>

#include <iostream>
#include <optional>

#include "cli_common.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/error.hpp"
#include "tcal/input_file.hpp"
#include "tcal/json_file.hpp"
#include "tcal/sightings.hpp"

namespace tcal::cli {
namespace {

/// Exit status of a calibration that fails the test (`check`) or of two
/// that differ (`compare`): distinct from 1 (failure) and 2 (bad input).
constexpr int kRecalibrate = 3;

/// The JSON to `-o` (atomically) or, with --json, to standard output.
void emit_json(const nlohmann::ordered_json& j, const std::optional<std::string>& output,
               bool to_stdout) {
  if (output) {
    OutputFile f(*output);
    f.stream() << j.dump(2) << "\n";
    f.commit();
  }
  if (to_stdout) std::cout << j.dump(2) << "\n";
}

}  // namespace

ReadCalibration read_with_uncertainty(const std::string& path) {
  const std::string text = read_text_file(path);
  ReadCalibration r{parse_calibration(text, path), {}};
  if (r.cal.kind != CalibrationKind::fine)
    throw InputError(path, 0, 0,
                     "a coarse calibration has no covariance to test against: check, compare and "
                     "monitor take fine ones");
  r.u = stored_uncertainty(r.cal, path, text);
  return r;
}

void register_check(CLI::App& app, Action& action) {
  struct Opts {
    std::string calibration, input;
    std::optional<std::string> output, lever_arm;
    bool json = false;
    double refraction_k = 0.0, wavelength_um = kDefaultWavelengthUm;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "check",
      "test a few sightings against a stored calibration: holds (exit 0) or recalibrate (exit 3)");
  cmd->add_option("--calibration,-c", o->calibration, "calibration JSON (tcal fine)")->required();
  cmd->add_option("SIGHTINGS.csv", o->input, "sightings with encoder readings and known targets")
      ->required();
  cmd->add_option("-o,--output", o->output, "write the result as JSON to this file");
  cmd->add_flag("--json", o->json, "print the result as JSON on standard output");
  add_refraction_option(*cmd, o->refraction_k);
  add_lever_arm_option(*cmd, o->lever_arm, "the calibration's lever_arm_i_m");
  add_wavelength_option(*cmd, o->wavelength_um);
  cmd->callback([o, &action] {
    action = [o] {
      std::vector<NamedOutput> outputs;
      if (o->output) outputs.push_back({"-o", *o->output});
      if (o->json) outputs.push_back({"--json", "-"});
      check_distinct_outputs(outputs);
      const ReadCalibration rc = read_with_uncertainty(o->calibration);
      SightingRequirements req{true, true, o->refraction_k};
      req.lever_arm_i_m = lever_arm_from(o->lever_arm, rc.cal.lever_arm_i_m);
      req.wavelength_um = o->wavelength_um;
      const auto s = read_sightings(o->input, req);
      std::size_t dubious = 0;
      for (const auto& x : s) dubious += x.time_dubious;
      warn_dubious_time(dubious);
      if (s.size() < 3)
        throw InputError(o->input, 0, 0,
                         fmt::format("{} sightings; check needs at least 3", s.size()));
      const CheckResult r = check_calibration(rc.cal, rc.u, s);
      emit_json(to_json(r), o->output, o->json);
      const int rc_exit = r.holds ? 0 : kRecalibrate;
      if (o->json) return rc_exit;
      std::ostream& out = human_stream(outputs);
      out << fmt::format("check of {} on {} ({} sightings)\n", o->calibration, o->input,
                         r.sightings);
      if (r.statistic == "F")
        out << fmt::format(
            "test: χ² = {:.3f} on {} dof, the noise scale known from {:.1f} dof: F = {:.3f}, p = "
            "{:.4g}; threshold F {:.3f} (χ² {:.3f}) at {:g} %\n",
            r.chi2, r.dof, r.noise_dof, r.value, r.p_value, r.threshold, r.threshold_chi2,
            100 * r.level);
      else
        out << fmt::format("test: χ² = {:.3f} on {} dof, p = {:.4g}; threshold {:.3f} at {:g} %\n",
                           r.chi2, r.dof, r.p_value, r.threshold, 100 * r.level);
      out << fmt::format("{:<10} {:>12} {:>10} {:>7} {:>12} {:>10}  {}\n", "parameter", "moved",
                         "sigma", "z", "step", "sigma", "unit");
      for (const CheckParameter& p : r.correction)
        out << fmt::format("{:<10} {:>+12.6f} {:>10.6f} {:>+7.2f} {:>12} {:>10}  {}{}\n", p.name,
                           p.moved, p.sigma, p.z, p.step ? fmt::format("{:+.6f}", *p.step) : "—",
                           p.step_sigma ? fmt::format("{:.6f}", *p.step_sigma) : "—", p.unit,
                           p.stored ? "" : " (not in the calibration)");
      if (r.moved_most) {
        const CheckParameter& p = r.correction[*r.moved_most];
        out << fmt::format(
            "moved most: {} (z = {:+.2f}): {:+.6f} ± {:.6f} {} with the stored "
            "calibration as prior{}\n",
            p.name, p.z, p.moved, p.sigma, p.unit,
            p.step ? fmt::format(", a step of {:+.6f} ± {:.6f} {} from the sightings "
                                 "alone",
                                 *p.step, *p.step_sigma, p.unit)
                   : "");
      }
      out << fmt::format(
          "pointing over elevations {:.2f}° to {:.2f}°, azimuths {:.2f}° to {:.2f}°{}: stored 1σ "
          "{:.6f}°; now {:.6f}° RMS (shift {:.6f}° RMS, {:.6f}° max)\n",
          r.domain_el_deg[0], r.domain_el_deg[1], r.domain_az_deg[0], r.domain_az_deg[1],
          r.domain_from_file ? "" : " (default)", r.pointing_stored_sigma_deg,
          r.pointing_now_rms_deg, r.pointing_shift_rms_deg, r.pointing_shift_max_deg);
      for (const auto& n : r.notes) out << "note: " << n << "\n";
      out << (r.holds ? "verdict: HOLDS (exit 0)\n"
                      : "verdict: RECALIBRATE (exit 3): the sightings reject the calibration\n");
      return rc_exit;
    };
  });
}

void register_compare(CLI::App& app, Action& action) {
  struct Opts {
    std::string a, b;
    std::optional<std::string> output;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "compare",
      "two calibrations of one system: parameter differences with σ and z, χ², pointing "
      "difference (exit 0 consistent, 3 different)");
  cmd->add_option("A.json", o->a, "first calibration")->required();
  cmd->add_option("B.json", o->b, "second calibration")->required();
  cmd->add_option("-o,--output", o->output, "write the result as JSON to this file");
  cmd->add_flag("--json", o->json, "print the result as JSON on standard output");
  cmd->callback([o, &action] {
    action = [o] {
      std::vector<NamedOutput> outputs;
      if (o->output) outputs.push_back({"-o", *o->output});
      if (o->json) outputs.push_back({"--json", "-"});
      check_distinct_outputs(outputs);
      const ReadCalibration a = read_with_uncertainty(o->a);
      const ReadCalibration b = read_with_uncertainty(o->b);
      const CompareResult r = compare_calibrations(a.cal, a.u, b.cal, b.u);
      emit_json(to_json(r), o->output, o->json);
      const int rc_exit = r.consistent ? 0 : kRecalibrate;
      if (o->json) return rc_exit;
      std::ostream& out = human_stream(outputs);
      out << fmt::format("compare {} (A) with {} (B)\n", o->a, o->b);
      out << fmt::format("{:<10} {:>12} {:>10} {:>7}  {}\n", "parameter", "A − B", "sigma", "z",
                         "unit");
      for (const CompareParameter& p : r.parameters)
        out << fmt::format("{:<10} {:>+12.6f} {:>10.6f} {:>7}  {}\n", p.name, p.diff, p.sigma,
                           p.z ? fmt::format("{:+.2f}", *p.z) : "—", p.unit);
      if (r.statistic == "F")
        out << fmt::format(
            "test: χ² = {:.3f} on {} dof, the noise scales known from {:.1f} dof: F = {:.3f}, p = "
            "{:.4g}; threshold F {:.3f} (χ² {:.3f}) at {:g} %\n",
            r.chi2, r.dof, r.noise_dof, r.value, r.p_value, r.threshold, r.threshold_chi2,
            100 * r.level);
      else
        out << fmt::format("test: χ² = {:.3f} on {} dof, p = {:.4g}; threshold {:.3f} at {:g} %\n",
                           r.chi2, r.dof, r.p_value, r.threshold, 100 * r.level);
      out << fmt::format(
          "pointing difference over elevations {:.2f}° to {:.2f}°, azimuths {:.2f}° to "
          "{:.2f}°{}: max {:.6f}° (at az {:.2f}°, el {:.2f}°), RMS {:.6f}°\n",
          r.domain_el_deg[0], r.domain_el_deg[1], r.domain_az_deg[0], r.domain_az_deg[1],
          r.domain_from_file ? "" : " (default)", r.pointing_max_deg, r.worst_az_deg,
          r.worst_el_deg, r.pointing_rms_deg);
      for (const auto& n : r.notes) out << "note: " << n << "\n";
      out << (r.consistent
                  ? "verdict: CONSISTENT (exit 0)\n"
                  : "verdict: DIFFERENT (exit 3): the calibrations differ beyond their σ\n");
      return rc_exit;
    };
  });
}

}  // namespace tcal::cli
