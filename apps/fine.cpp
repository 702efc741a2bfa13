// tcal fine: field fine calibration of T_i_t (paper sections 4, 6.2) and beyond.
#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <ctime>
#include <iostream>
#include <optional>
#include <sstream>

#include "cli_common.hpp"
#include "tcal/angle.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/sha256.hpp"
#include "tcal/version.hpp"

namespace tcal::cli {
namespace {

std::string utc_now() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return buf;
}

void parse_terms(const std::string& text, FineOptions& o) {
  if (text == "auto") return void(o.terms = TermSelection::automatic);
  if (text == "none") return void(o.terms = TermSelection::none);
  if (text == "all") return void(o.terms = TermSelection::all);
  o.terms = TermSelection::list;
  std::istringstream ss(text);
  std::string name;
  while (std::getline(ss, name, ',')) {
    bool known = false;
    for (int t = 0; t < kMountTermCount; ++t)
      if (name == mount_term_name(static_cast<MountTerm>(t))) o.term_list[t] = known = true;
    if (!known)
      throw InputError("--terms: unknown term '" + name +
                       "' (use auto, none, all or a list of IE, CA, NPAE, TF)");
  }
}

nlohmann::json matrix_json(const Eigen::MatrixXd& m, double scale) {
  nlohmann::json j = nlohmann::json::array();
  for (int r = 0; r < m.rows(); ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c) * scale);
    j.push_back(row);
  }
  return j;
}

}  // namespace

void register_fine(CLI::App& app, Action& action) {
  struct Opts {
    std::string input, method = "ml", terms = "auto";
    std::optional<std::string> output, noise_file, coarse_file;
    bool no_robust = false;
    double refraction_k = 0.0;
    NoiseModel noise;
    std::optional<double> s_heading, s_pitch, s_roll, s_track, s_enc, s_target, s_pos;
  };
  auto o = std::make_shared<Opts>();
  auto* cmd = app.add_subcommand(
      "fine", "fine calibration of T_i_t from sightings of targets of known direction");
  cmd->add_option("SIGHTINGS.csv", o->input, "sightings CSV ('-' for standard input)")->required();
  cmd->add_option("-o,--output", o->output,
                  "calibration JSON (default: standard output, report on standard error)");
  cmd->add_option("--method", o->method,
                  "ml: maximum likelihood, the most accurate (default); svd: weighted SVD; "
                  "paper: exactly eq. 11 on three sightings")
      ->check(CLI::IsMember({"ml", "svd", "paper"}))
      ->capture_default_str();
  cmd->add_flag("--no-robust", o->no_robust, "keep every sighting (no outlier exclusion)");
  cmd->add_option("--terms", o->terms,
                  "mount terms to fit: auto (when the data support them), none, all, or a list "
                  "such as IE,CA")
      ->capture_default_str();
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
  cmd->callback([o, &action] {
    action = [o] {
      FineOptions fo;
      fo.method = parse_fine_method(o->method);
      fo.robust = !o->no_robust && fo.method != FineMethod::paper;
      if (fo.method == FineMethod::ml) parse_terms(o->terms, fo);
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
      if (o->coarse_file) {
        const Calibration co = read_calibration(*o->coarse_file);
        fo.mount_seed[MountTerm::IE] = co.mount[MountTerm::IE];
      }
      HashingInput in(o->input);  // hashed as read: a FIFO or <(...) works
      const std::vector<Sighting> s =
          read_sightings(in.stream(), in.source(), {true, true, o->refraction_k});
      const FineResult r = fine_calibrate(s, fo);

      Calibration cal = r.calibration;
      cal.kind = CalibrationKind::fine;
      const EulerRad e = matrix_to_euler(cal.T_i_t);
      const Eigen::Vector3d sig = r.angles_covariance.diagonal().cwiseMax(0).cwiseSqrt();
      nlohmann::json unc = {
          {"angles_sigma_deg",
           {{"alpha", rad_to_deg(sig[0])}, {"beta", rad_to_deg(sig[1])}, {"gamma", rad_to_deg(sig[2])}}},
          {"angles_covariance_deg2", matrix_json(r.angles_covariance, std::pow(rad_to_deg(1), 2))},
          {"rotation_covariance_deg2", matrix_json(r.rotation_covariance, std::pow(rad_to_deg(1), 2))},
          {"parameters", r.parameter_names},
          {"correlation", matrix_json(r.correlation, 1.0)},
          {"predicted_pointing_sigma_deg", r.predicted_pointing_sigma_deg}};
      nlohmann::json msig = nlohmann::json::object();
      nlohmann::json fitted = nlohmann::json::array();
      for (int t = 0; t < kMountTermCount; ++t) {
        const std::string n = mount_term_name(static_cast<MountTerm>(t));
        if (r.terms_fitted[t]) {
          fitted.push_back(n);
          msig[n + "_deg"] = rad_to_deg(std::sqrt(std::max(r.terms_covariance(t, t), 0.0)));
        }
      }
      unc["mount_sigma_deg"] = msig;
      nlohmann::json res = nlohmann::json::array();
      nlohmann::json excluded = nlohmann::json::array();
      for (const auto& x : r.residuals) {
        res.push_back({{"id", x.id},
                       {"line", x.line},
                       {"az_deg", x.az_deg},
                       {"el_deg", x.el_deg},
                       {"total_deg", x.total_deg},
                       {"normalized", x.normalized},
                       {"outlier", x.outlier}});
        if (x.outlier) excluded.push_back(x.id);
      }
      nlohmann::json fit = {{"method", to_string(r.method)},
                            {"robust", fo.robust},
                            {"sightings", s.size()},
                            {"used", r.used},
                            {"excluded", excluded},
                            {"rms_residual_deg", r.rms_deg},
                            {"chi2", r.chi2},
                            {"dof", r.dof},
                            {"reduced_chi2", r.dof > 0 ? r.chi2 / r.dof : 0.0},
                            {"converged", r.converged},
                            {"terms_fitted", fitted},
                            {"term_selection", r.term_selection_log},
                            {"warnings", r.warnings}};
      if (r.eq11_matrix) {
        fit["eq11_matrix"] = matrix_json(*r.eq11_matrix, 1.0);
        fit["eq11_orthogonality_error"] = *r.eq11_orthogonality_error;
      }
      cal.extra["uncertainty"] = unc;
      cal.extra["fit"] = fit;
      cal.extra["noise_model"] = to_json(fo.noise);
      cal.extra["residuals"] = res;
      cal.extra["provenance"] = {
          {"tool", std::string("tcal ") + kVersion},
          {"command", "fine"},
          {"input", o->input},
          {"input_sha256", in.sha256_hex()},
          {"time_utc", utc_now()}};

      std::ostream& rep = report_stream(o->output);
      rep << fmt::format("fine calibration ({}), {} sightings, {} used\n", to_string(r.method),
                         s.size(), r.used);
      rep << fmt::format("  T_i_t angles (eq. 3): alpha {:+.6f}° ± {:.6f}°, beta {:+.6f}° ± {:.6f}°, "
                         "gamma {:+.6f}° ± {:.6f}°\n",
                         rad_to_deg(e.alpha_rad), rad_to_deg(sig[0]), rad_to_deg(e.beta_rad),
                         rad_to_deg(sig[1]), rad_to_deg(e.gamma_rad), rad_to_deg(sig[2]));
      for (int t = 0; t < kMountTermCount; ++t)
        if (r.terms_fitted[t] || cal.mount.term_rad[t] != 0.0)
          rep << fmt::format("  {:<5} {:+.6f}°{}\n", mount_term_name(static_cast<MountTerm>(t)),
                             rad_to_deg(cal.mount.term_rad[t]),
                             r.terms_fitted[t]
                                 ? fmt::format(" ± {:.6f}°",
                                               rad_to_deg(std::sqrt(r.terms_covariance(t, t))))
                                 : std::string(" (fixed)"));
      if (r.eq11_orthogonality_error)
        rep << fmt::format("  eq. 11 matrix departs from a rotation by {:.3g} (|RᵀR − I|); "
                           "written as its nearest rotation\n",
                           *r.eq11_orthogonality_error);
      rep << fmt::format("  RMS residual {:.6f}°, reduced chi2 {:.3f}\n", r.rms_deg,
                         r.dof > 0 ? r.chi2 / r.dof : 0.0);
      rep << fmt::format("  predicted pointing accuracy of the calibration: {:.6f}° (1σ)\n",
                         r.predicted_pointing_sigma_deg);
      constexpr std::size_t kMaxRows = 40;
      rep << fmt::format("  {:>10} {:>6} {:>12} {:>12} {:>12} {:>8}\n", "id", "line", "az_deg",
                         "el_deg", "total_deg", "norm");
      std::size_t shown = 0;
      for (const auto& x : r.residuals) {
        if (shown >= kMaxRows && !x.outlier) continue;
        ++shown;
        rep << fmt::format("  {:>10} {:>6} {:>+12.6f} {:>+12.6f} {:>12.6f} {:>8.2f}{}\n", x.id,
                           x.line, x.az_deg, x.el_deg, x.total_deg, x.normalized,
                           x.outlier ? "  EXCLUDED" : "");
      }
      if (r.residuals.size() > shown)
        rep << fmt::format("  ... {} more rows in the calibration file\n", r.residuals.size() - shown);
      for (const auto& w : r.warnings) rep << "warning: " << w << "\n";
      emit_calibration(cal, o->output, rep);
      return 0;
    };
  });
}

}  // namespace tcal::cli
