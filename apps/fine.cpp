// tcal fine: field fine calibration of T_i_t (paper sections 4, 6.2) and beyond.
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <iostream>
#include <optional>

#include "cli_common.hpp"
#include "tcal/angle.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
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
  std::string input, method = "ml", terms = "auto", format = "csv";
  std::optional<std::string> output, noise_file, coarse_file, residuals, lever_arm;
  std::vector<std::string> term_priors;
  double wavelength_um = 4.0;
  bool no_robust = false, given_noise = false, estimate_lever_arm = false;
  double refraction_k = 0.0;
  std::optional<double> latency_s;
  NoiseModel noise;
  std::optional<double> s_heading, s_pitch, s_roll, s_track, s_enc, s_target, s_pos;
};

void add_fine_options(CLI::App* cmd, Opts* o) {
  cmd->add_option("SIGHTINGS.csv", o->input, "sightings CSV ('-' for standard input)")->required();
  cmd->add_option("-o,--output", o->output,
                  "calibration JSON (default: standard output, report on standard error)");
  cmd->add_option("--format", o->format,
                  "input format: csv (SPEC section 3) or tpoint (a TPOINT alt-az data file, "
                  "read as sightings of a fixed mount)")
      ->check(CLI::IsMember({"csv", "tpoint"}))
      ->capture_default_str();
  cmd->add_option("--residuals", o->residuals,
                  "per-sighting residuals CSV (id, line, residuals, normalised, outlier flag)");
  cmd->add_option("--method", o->method,
                  "ml: maximum likelihood, the most accurate (default); svd: weighted SVD; "
                  "paper: exactly eq. 11 on three sightings")
      ->check(CLI::IsMember({"ml", "svd", "paper"}))
      ->capture_default_str();
  cmd->add_flag("--no-robust", o->no_robust, "keep every sighting (no outlier exclusion)");
  cmd->add_flag("--given-noise", o->given_noise,
                "take the noise figures as given (default: they fix only the ratios within the "
                "INS-attitude and line-of-sight groups, whose scales are estimated from the data)");
  cmd->add_option("--terms", o->terms,
                  "mount terms to fit: auto (when the data support them), none, all, or a list "
                  "such as IE,CA,TF,HASA (docs/mount-model.md)")
      ->capture_default_str();
  cmd->add_option("--term-prior", o->term_priors,
                  "TERM=DEG: a Gaussian prior of σ DEG on a mount term, centred on its seed (0, "
                  "or --coarse's IE); the term is fitted with it, the posterior mode (repeat for "
                  "more terms; TERM=none: no prior)");
  cmd->add_option("--noise", o->noise_file, "sensor profile JSON overriding the noise figures");
  cmd->add_option("--coarse", o->coarse_file,
                  "coarse calibration whose elevation zero seeds the IE term");
  cmd->add_option("--sigma-heading", o->s_heading, "INS heading 1σ, deg")
      ->check(finite_in(0, 90));
  cmd->add_option("--sigma-pitch", o->s_pitch, "INS pitch 1σ, deg")
      ->check(finite_in(0, 90));
  cmd->add_option("--sigma-roll", o->s_roll, "INS roll 1σ, deg")
      ->check(finite_in(0, 90));
  cmd->add_option("--sigma-tracking", o->s_track, "LOS centring 1σ per axis, deg")
      ->check(finite_in(0, 90));
  cmd->add_option("--sigma-encoder", o->s_enc, "encoder 1σ, deg")
      ->check(finite_in(0, 90));
  cmd->add_option("--sigma-target", o->s_target, "target angle 1σ per axis, deg")
      ->check(finite_in(0, 90));
  cmd->add_option("--sigma-position", o->s_pos, "position 1σ per axis, m")
      ->check(finite_in(0, 1e5));
  add_refraction_option(*cmd, o->refraction_k);
  add_lever_arm_option(*cmd, *&o->lever_arm,
                       "none: the sightings' positions are the turntable centre's");
  cmd->add_flag("--estimate-lever-arm", o->estimate_lever_arm,
                "estimate the lever arm (from --lever-arm or 0) from targets at a finite range "
                "(target positions); --method ml");
  cmd->add_option("--latency", o->latency_s,
                  "INS time minus turntable time, s, fixed (default: estimated when the "
                  "sightings have INS rate columns, else 0)")
      ->check(finite_in(-10, 10));
  add_wavelength_option(*cmd, o->wavelength_um);
}

/// The options of the fit, from the flags.
FineOptions fine_options_from(const Opts* o) {
  FineOptions fo;
  fo.method = parse_fine_method(o->method);
  fo.robust = !o->no_robust && fo.method != FineMethod::paper;
  fo.estimate_noise = !o->given_noise;
  parse_term_selection(o->terms, fo.terms, fo.term_list, "--terms");
  if (fo.method != FineMethod::ml && o->terms != "auto" && o->terms != "none")
    throw InputError("--terms: mount terms are fitted by --method ml only");
  if (fo.method != FineMethod::ml) fo.terms = TermSelection::none;
  apply_term_priors(o->term_priors, fo, "--term-prior");
  if (o->noise_file) fo.noise = read_noise_profile(*o->noise_file, fo.noise);
  for (auto [flag, member] : {std::pair{&o->s_heading, &NoiseModel::heading_deg},
                              std::pair{&o->s_pitch, &NoiseModel::pitch_deg},
                              std::pair{&o->s_roll, &NoiseModel::roll_deg},
                              std::pair{&o->s_track, &NoiseModel::tracking_deg},
                              std::pair{&o->s_enc, &NoiseModel::encoder_deg},
                              std::pair{&o->s_target, &NoiseModel::target_angle_deg},
                              std::pair{&o->s_pos, &NoiseModel::position_m}}) {
    if (!*flag) continue;
    if (!(**flag >= 0) || !std::isfinite(**flag))
      throw InputError("noise figures must be non-negative numbers");
    fo.noise.*member = **flag;
  }
  fo.latency_s = o->latency_s;
  fo.estimate_lever_arm = o->estimate_lever_arm;
  fo.lever_arm_i_m = lever_arm_from(o->lever_arm, Eigen::Vector3d::Zero());
  if (o->coarse_file) {
    const Calibration co = read_calibration(*o->coarse_file);
    fo.mount_seed[MountTerm::IE] = co.mount[MountTerm::IE];
  }
  return fo;
}

/// Reads, calibrates, reports and writes.
int run_fine(const Opts* o) {
  std::vector<NamedOutput> outputs{{"-o", o->output.value_or("-")}};
  if (o->residuals) outputs.push_back({"--residuals", *o->residuals});
  check_distinct_outputs(outputs);
  const FineOptions fo = fine_options_from(o);
  HashingInput in(o->input);  // hashed as read: a FIFO or <(...) works
  SightingRequirements req{true, true, o->refraction_k};
  req.lever_arm_i_m = fo.lever_arm_i_m;
  req.wavelength_um = o->wavelength_um;
  // Each row is prepared as it is read: at 10⁶ rows the parsed sightings
  // would double the memory of the fit.
  FineSightings prepared(fo);
  std::size_t dubious = 0;
  auto add = [&](const Sighting& x) {
    dubious += x.time_dubious;
    prepared.add(x);
  };
  std::size_t n = 0;
  if (o->format == "tpoint") {
    n = for_each_tpoint_sighting(in.stream(), in.source(), add);
  } else {
    n = for_each_sighting(in.stream(), in.source(), req, add);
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
