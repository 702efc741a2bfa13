// tcal coarse: indoor coarse calibration from three electronic-level readings.
#include <fmt/format.h>

#include <cmath>
#include <iostream>
#include <optional>

#include "cli_common.hpp"
#include "tcal/angle.hpp"
#include "tcal/calibration_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/coarse.hpp"
#include "tcal/version.hpp"

namespace tcal::cli {

void register_coarse(CLI::App& app, Action& action) {
  struct Opts {
    double az0 = 0, az180 = 0, az90 = 0, ins_pitch = 0, ins_roll = 0, encoder_el = 0;
    std::string unit = "deg";
    ElectronicLevel level;
    double heading_tol = 2.0, fov = 1.0;
    std::optional<std::string> output;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "coarse",
      "coarse calibration (elevation zero, ΔP, ΔR) from electronic-level readings; SPEC section 2");
  cmd->add_option("--level-az0", o->az0, "level reading at azimuth 0, elevation near zero")
      ->required()->check(finite_in(-1e6, 1e6));
  cmd->add_option("--level-az180", o->az180, "level reading at azimuth 180, same elevation")
      ->required()->check(finite_in(-1e6, 1e6));
  cmd->add_option("--level-az90", o->az90, "level reading at azimuth 90, elevation at true zero")
      ->required()->check(finite_in(-1e6, 1e6));
  cmd->add_option("--ins-pitch", o->ins_pitch, "INS pitch during the session, deg")->required()
      ->check(finite_in(-90, 90));
  cmd->add_option("--ins-roll", o->ins_roll, "INS roll during the session, deg")->required()
      ->check(finite_in(-90, 90));
  cmd->add_option("--encoder-el", o->encoder_el,
                  "elevation encoder reading at the first two readings, deg")
      ->capture_default_str()->check(finite_in(-90, 90));
  cmd->add_option("--level-unit", o->unit, "unit of the readings")
      ->check(CLI::IsMember({"deg", "arcsec", "digits"}))
      ->capture_default_str();
  cmd->add_option("--level-digit", o->level.digit_mm_per_m, "one level digit in mm/m")
      ->check(positive_up_to(100))
      ->capture_default_str();
  cmd->add_option("--level-range", o->level.range_digits, "level display range, ± digits")
      ->check(positive_up_to(1e6))
      ->capture_default_str();
  cmd->add_option("--heading-tolerance", o->heading_tol,
                  "mounting tolerance of the INS heading against the turntable, deg (sets the "
                  "azimuth search band)")
      ->check(finite_in(0, 180))
      ->capture_default_str();
  cmd->add_option("--fov", o->fov, "tracker field of view, deg")
      ->check(positive_up_to(180))
      ->capture_default_str();
  cmd->add_option("-o,--output", o->output,
                  "calibration JSON (default: standard output, report on standard error)");
  cmd->callback([o, &action] {
    action = [o] {
      const LevelUnit unit = parse_level_unit(o->unit);
      CoarseInput in;
      in.readings = {o->level.to_deg(o->az0, unit, "--level-az0"),
                     o->level.to_deg(o->az180, unit, "--level-az180"),
                     o->level.to_deg(o->az90, unit, "--level-az90")};
      in.ins_pitch_deg = o->ins_pitch;
      in.ins_roll_deg = o->ins_roll;
      in.encoder_el_deg = o->encoder_el;
      const CoarseResult r = coarse_calibrate(in);
      const Calibration cal =
          coarse_calibration_file(r, in, {o->level, o->unit, o->heading_tol, o->fov}, {"coarse", "", "", ""});
      const CoarseAccuracy acc = coarse_accuracy(o->level, o->heading_tol, o->fov);
      const double q = o->level.resolution_deg();
      const double el_sigma = acc.elevation_sigma_deg, az_band = acc.azimuth_search_band_deg;

      std::ostream& report = report_stream(o->output);
      report << fmt::format(
          "coarse calibration (level readings, SPEC section 2)\n"
          "  LOS elevation at encoder {:.6f}°: alpha0 = {:+.6f}°  (small-angle {:+.6f}°)\n"
          "  elevation index IE = {:+.6f}°   (true elevation = encoder + IE)\n"
          "  turntable pitch P_t = {:+.6f}°  (small-angle {:+.6f}°)\n"
          "  turntable roll  R_t = {:+.6f}°  (small-angle {:+.6f}°)\n"
          "  dP = P_t - P = {:+.6f}°   dR = R_t - R = {:+.6f}°\n"
          "not known after a coarse calibration:\n"
          "  heading offset INS -> turntable is not calibrated: search the azimuth within\n"
          "  ±{:.2f}° of the command (mounting tolerance {:.2f}° + half the {:.2f}° field of view)\n"
          "  elevation accuracy from the level's {:.2f}″ resolution: 1σ {:.2f}″, worst case {:.2f}″\n",
          o->encoder_el, r.alpha0_deg, r.alpha0_small_deg, r.elevation_index_deg, r.pitch_t_deg,
          r.pitch_t_small_deg, r.roll_t_deg, r.roll_t_small_deg, r.delta_pitch_deg,
          r.delta_roll_deg, az_band, o->heading_tol, o->fov, q * 3600, el_sigma * 3600, q * 3600);
      emit_calibration(cal, o->output, report);
      return 0;
    };
  });
}

}  // namespace tcal::cli
