// tcal fine: field fine calibration of T_i_t (paper sections 4, 6.2) and beyond.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <limits>
#include <optional>
#include <tuple>

#include "cli_common.hpp"
#include "tcal/angle.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/calibration_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/fine_request.hpp"
#include "tcal/noise_model.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/celestial.hpp"
#include "tcal/pointing.hpp"
#include "tcal/sha256.hpp"
#include "tcal/tpoint.hpp"

namespace tcal::cli {
namespace {

void print_report(std::ostream& rep, const FineResult& r, std::size_t n) {
  rep << fmt::format("fine calibration ({}), {} sightings, {} used\n", to_string(r.method), n,
                     r.used);
  const EulerRad e = matrix_to_euler(r.calibration.T_i_t);
  const Eigen::Vector3d sig = r.angles_covariance.diagonal().cwiseMax(0).cwiseSqrt();
  rep << fmt::format("  T_i_t angles (eq. 3): alpha {:+.6f}° ± {:.6f}°, beta {:+.6f}° ± {:.6f}°, "
                     "gamma {:+.6f}° ± {:.6f}°\n",
                     rad_to_deg(e.alpha_rad), rad_to_deg(sig[0]), rad_to_deg(e.beta_rad),
                     rad_to_deg(sig[1]), rad_to_deg(e.gamma_rad), rad_to_deg(sig[2]));
  for (const Parameter& p : r.parameters.parameters) {
    if (p.block == "T_i_t" || (!p.fitted && p.value == 0.0)) continue;
    const std::string u = p.unit == "deg" ? "°" : " " + p.unit;
    rep << fmt::format("  {:<5} {:+.6f}{}{}\n", p.name, p.value, u,
                       p.fitted ? fmt::format(" ± {:.6f}{}", p.sigma, u) : std::string(" (fixed)"));
  }
  if (r.eq11_orthogonality_error)
    rep << fmt::format("  eq. 11 matrix departs from a rotation by {:.3g} (|RᵀR − I|); "
                       "written as its nearest rotation\n",
                       *r.eq11_orthogonality_error);
  rep << fmt::format("  RMS residual {:.6f}°, reduced chi2 {:.3f}\n", r.rms_deg,
                     r.dof > 0 ? r.chi2 / r.dof : 0.0);
  rep << fmt::format("  noise ({}): INS heading {:.6f}°, pitch/roll {:.6f}°/{:.6f}°; tracking {:.6f}°, "
                     "encoder {:.6f}° (given ×{:.3g} and ×{:.3g})\n",
                     r.noise_method, r.noise_used.heading_deg, r.noise_used.pitch_deg,
                     r.noise_used.roll_deg, r.noise_used.tracking_deg, r.noise_used.encoder_deg,
                     std::sqrt(r.noise_factor[0]), std::sqrt(r.noise_factor[1]));
  if (r.noise_positions.factor > 0)
    rep << fmt::format("  target positions {:.3g} m (given {:.3g} m): {}\n", r.noise_used.position_m,
                       r.noise_given.position_m, r.noise_positions.note);
  rep << fmt::format("  predicted pointing accuracy of the calibration: {:.6f}° (1σ) {}\n",
                     r.predicted_pointing_sigma_deg,
                     pointing_domain_text(r.pointing_elevations_deg[0], r.pointing_elevations_deg[1],
                                          r.pointing_azimuths_deg[0], r.pointing_azimuths_deg[1]));
  if (r.correlation_lags > 0)
    rep << fmt::format("  successive sightings share their errors: correlation time {:.1f} sightings "
                       "({} lags), accounted for in the uncertainty\n",
                       r.correlation_time, r.correlation_lags);
  constexpr std::size_t kMaxRows = 40;
  rep << fmt::format("  {:>10} {:>6} {:>12} {:>12} {:>12} {:>8}\n", "id", "line", "az_deg",
                     "el_deg", "total_deg", "norm");
  std::size_t shown = 0;
  for (const auto& x : r.residuals) {
    if (shown >= kMaxRows && !x.outlier) continue;
    if (shown >= 2 * kMaxRows) break;
    ++shown;
    rep << fmt::format("  {:>10} {:>6} {:>+12.6f} {:>+12.6f} {:>12.6f} {:>8.2f}{}\n", x.id, x.line,
                       x.az_deg, x.el_deg, x.total_deg, x.normalized,
                       x.outlier ? "  EXCLUDED" : "");
  }
  if (r.residuals.size() > shown)
    rep << fmt::format("  ... {} more rows (--residuals FILE.csv writes them all)\n",
                       r.residuals.size() - shown);
  for (const auto& w : r.warnings) rep << "warning: " << w << "\n";
}

struct Opts {
  std::string input;
  std::optional<std::string> output, residuals, lever_arm;
  bool no_robust = false;
  FineRequest req;  // checked by fine_setup(), as Python's are
};

/// A number in the one syntax (number.hpp); its range `shown` in the help
/// is checked by fine_setup(), as Python's keywords are.
CLI::Validator a_number(const NumberRange& shown) {
  CLI::Validator v =
      finite_in(-std::numeric_limits<double>::max(), std::numeric_limits<double>::max());
  v.description("NUMBER in " + shown.text());
  return v;
}

void add_fine_options(CLI::App* cmd, Opts* o) {
  FineRequest& r = o->req;
  cmd->add_option("SIGHTINGS.csv", o->input, "sightings CSV ('-' for standard input)")->required();
  cmd->add_option("-o,--output", o->output,
                  "calibration JSON (default: standard output, report on standard error)");
  cmd->add_option("--format", r.format,
                  "input format: csv (SPEC section 3) or tpoint (a TPOINT alt-az data file, "
                  "read as sightings of a fixed mount)")
      ->type_name("csv|tpoint")
      ->capture_default_str();
  cmd->add_option("--residuals", o->residuals,
                  "per-sighting residuals CSV (id, line, residuals, normalised, outlier flag)");
  cmd->add_option("--method", r.method,
                  "ml: maximum likelihood, the most accurate (default); svd: weighted SVD; "
                  "paper: exactly eq. 11 on three sightings")
      ->type_name("ml|svd|paper")
      ->capture_default_str();
  cmd->add_flag("--no-robust", o->no_robust, "keep every sighting (no outlier exclusion)");
  cmd->add_flag("--given-noise", r.given_noise,
                "take the noise figures as given (default: they fix only the ratios within the "
                "INS-attitude and line-of-sight groups, whose scales are estimated from the data)");
  cmd->add_option("--terms", r.terms,
                  "mount terms to fit: auto (when the data support them), none, all, or a list "
                  "such as IE,CA,TF,HASA (docs/mount-model.md)")
      ->capture_default_str();
  cmd->add_option("--term-prior", r.term_prior,
                  "TERM=DEG: a Gaussian prior of σ DEG on a mount term, centred on its seed (0, "
                  "or --coarse's IE); the term is fitted with it, the posterior mode (repeat for "
                  "more terms; TERM=none: no prior)");
  cmd->add_option("--noise", r.noise_file, "sensor profile JSON overriding the noise figures");
  cmd->add_option("--coarse", r.coarse_file,
                  "coarse calibration whose elevation zero seeds the IE term");
  for (auto [flag, value, help] :
       {std::tuple{"--sigma-heading", &r.sigma_heading, "INS heading 1σ, deg"},
        std::tuple{"--sigma-pitch", &r.sigma_pitch, "INS pitch 1σ, deg"},
        std::tuple{"--sigma-roll", &r.sigma_roll, "INS roll 1σ, deg"},
        std::tuple{"--sigma-tracking", &r.sigma_tracking, "LOS centring 1σ per axis, deg"},
        std::tuple{"--sigma-encoder", &r.sigma_encoder, "encoder 1σ, deg"},
        std::tuple{"--sigma-target", &r.sigma_target, "target angle 1σ per axis, deg"},
        std::tuple{"--sigma-position", &r.sigma_position, "position 1σ per axis, m"}})
    cmd->add_option(flag, *value, help)
        ->check(a_number(noise_figure_range(value == &r.sigma_position ? "position_m" : "heading_deg")));
  cmd->add_option("--refraction-k", r.refraction_k,
                  "terrestrial refraction coefficient for targets given by positions "
                  "(0 = off, ~0.13 by day)")
      ->check(a_number({-kMaxRefractionK, kMaxRefractionK}));
  add_lever_arm_option(*cmd, *&o->lever_arm,
                       "none: the sightings' positions are the turntable centre's");
  cmd->add_flag("--estimate-lever-arm", r.estimate_lever_arm,
                "estimate the lever arm (from --lever-arm or 0) from targets at a finite range "
                "(target positions); --method ml");
  cmd->add_option("--latency", r.latency,
                  "INS time minus turntable time, s, fixed (default: estimated when "
                  "the sightings have INS rate columns, else 0)")
      ->check(a_number(kLatencyRangeS));
  cmd->add_option("--wavelength-um", r.wavelength_um,
                  "wavelength for the refraction of stars and bodies, micrometres (a "
                  "wavelength_um cell wins; >= 100 selects ERFA's radio model)")
      ->check(a_number({kMinWavelengthUm, kMaxWavelengthUm}))
      ->capture_default_str();
}

/// The checked setup of the fit, from the flags.
FineSetup fine_setup_from(const Opts* o) {
  FineRequest r = o->req;
  r.robust = !o->no_robust;
  if (o->lever_arm) {
    const auto v = parse_numbers(*o->lever_arm, "--lever-arm", 3, "X,Y,Z");
    r.lever_arm = Eigen::Vector3d(v[0], v[1], v[2]);
  }
  return fine_setup(r, OptionFace::flag);
}

/// Reads, calibrates, reports and writes.
int run_fine(const Opts* o) {
  std::vector<NamedOutput> outputs{{"-o", o->output.value_or("-")}};
  if (o->residuals) outputs.push_back({"--residuals", *o->residuals});
  check_distinct_outputs(outputs);
  const FineSetup setup = fine_setup_from(o);
  const FineOptions& fo = setup.options;
  HashingInput in(o->input);  // hashed as read: a FIFO or <(...) works
  // Each row is prepared as it is read: at 10⁶ rows the parsed sightings
  // would double the memory of the fit.
  FineSightings prepared(fo);
  std::size_t dubious = 0;
  auto add = [&](const Sighting& x) {
    dubious += x.time_dubious;
    prepared.add(x);
  };
  std::size_t n = 0;
  if (setup.tpoint) {
    n = for_each_tpoint_sighting(in.stream(), in.source(), add);
  } else {
    n = for_each_sighting(in.stream(), in.source(), setup.requirements, add);
  }
  warn_dubious_time(dubious);
  const FineResult r = fine_calibrate(std::move(prepared));
  Calibration cal = fine_calibration_file(r, fo, n, {"fine", o->input, in.sha256_hex(), ""});
  std::ostream& rep = human_stream(outputs);
  print_report(rep, r, n);
  if (o->residuals) {
    OutputFile res(*o->residuals);
    write_residuals_csv(r, res.stream());
    res.commit();
    rep << "wrote " << *o->residuals << "\n";
  }
  emit_calibration(cal, o->output, rep);
  return 0;
}

}  // namespace

void register_fine(CLI::App& app, Action& action) {
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "fine", "fine calibration of T_i_t from sightings of targets of known direction");
  add_fine_options(cmd, o.get());
  cmd->callback([o, &action] { action = [o] { return run_fine(o.get()); }; });
}

}  // namespace tcal::cli
