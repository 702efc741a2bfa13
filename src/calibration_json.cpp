#include "tcal/calibration_json.hpp"

#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>

#include "tcal/angle.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/csv.hpp"
#include "tcal/error.hpp"
#include "tcal/utc_time.hpp"
#include "tcal/input_file.hpp"
#include "tcal/json_file.hpp"
#include "tcal/version.hpp"

namespace tcal {
namespace {

constexpr double kMaxMountTermDeg = 10.0;

using json = nlohmann::json;
using ordered_json = nlohmann::ordered_json;

class Checker {
 public:
  Checker(const std::string& text, const std::string& source) : text_(text), source_(source) {}
  [[noreturn]] void fail(const std::string& key, const std::string& msg) const {
    const TextPosition l = key_position(text_, key);
    throw InputError(source_, l.line, l.column, "'" + key + "': " + msg);
  }
  double number(const json& j, const std::string& key) const {
    if (!j.is_number()) fail(key, "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(key, "not finite");
    return v;
  }
  /// A number in [-limit, limit] degrees.
  double degrees_within(const json& j, const std::string& key, double limit) const {
    const double v = number(j, key);
    // A huge value in %g: format_fixed would print hundreds of digits.
    if (std::abs(v) > limit)
      fail(key, fmt::format("{} is outside [-{:g}, {:g}] degrees",
                            std::abs(v) < 1e9 ? format_fixed(v, 6) : fmt::format("{:g}", v), limit,
                            limit));
    return v;
  }

 private:
  const std::string& text_;
  const std::string& source_;
};

}  // namespace

namespace {

/// format, version and kind.
CalibrationKind read_kind(const json& j, const Checker& c, const std::string& source) {
  if (!j.is_object()) throw InputError(source, 1, 1, "a calibration must be a JSON object");
  if (!j.contains("format")) throw InputError(source, 1, 1, "missing key 'format'");
  if (j["format"] != kCalibrationFormat)
    c.fail("format", std::string("expected \"") + kCalibrationFormat + "\"");
  if (!j.contains("version")) throw InputError(source, 1, 1, "missing key 'version'");
  if (!j["version"].is_number_integer() || j["version"].get<long long>() != kCalibrationVersion)
    c.fail("version", fmt::format("unsupported version {} (this tcal reads version {})",
                                  j["version"].dump(), kCalibrationVersion));
  if (!j.contains("kind")) throw InputError(source, 1, 1, "missing key 'kind'");
  if (j["kind"] == "fine") return CalibrationKind::fine;
  if (j["kind"] != "coarse") c.fail("kind", "expected \"fine\" or \"coarse\", got " + j["kind"].dump());
  return CalibrationKind::coarse;

}

/// T_i_t, and for a coarse file its offsets.
void read_rotation(const json& j, const Checker& c, const std::string& source, Calibration& cal) {
  if (!j.contains("T_i_t")) throw InputError(source, 1, 1, "missing key 'T_i_t'");
  const json& m = j["T_i_t"];
  if (!m.is_array() || m.size() != 3) c.fail("T_i_t", "expected 3 rows of 3 numbers");
  for (int r = 0; r < 3; ++r) {
    if (!m[r].is_array() || m[r].size() != 3) c.fail("T_i_t", "expected 3 rows of 3 numbers");
    for (int k = 0; k < 3; ++k) cal.T_i_t(r, k) = c.number(m[r][k], "T_i_t");
  }
  if (!is_rotation(cal.T_i_t, 1e-9))
    c.fail("T_i_t", fmt::format("not a rotation (|RᵀR − I| = {:.3g}, det = {:.12g})",
                                orthogonality_error(cal.T_i_t), cal.T_i_t.determinant()));

  if (cal.kind == CalibrationKind::coarse) {
    if (!j.contains("coarse") || !j["coarse"].is_object())
      throw InputError(source, 1, 1, "a coarse calibration needs the object 'coarse'");
    const json& co = j["coarse"];
    for (const char* key : {"delta_pitch_deg", "delta_roll_deg"})
      if (!co.contains(key)) c.fail("coarse", std::string("missing key '") + key + "'");
    // The turntable's tilt against the INS: beyond 90° it is no mounting
    // (and would be used by display and guide as it stands).
    cal.delta_pitch_deg = c.degrees_within(co["delta_pitch_deg"], "delta_pitch_deg", 90.0);
    cal.delta_roll_deg = c.degrees_within(co["delta_roll_deg"], "delta_roll_deg", 90.0);
  }
}

void read_mount(const json& j, const Checker& c, Calibration& cal) {
  if (j.contains("mount")) {
    const json& mo = j["mount"];
    if (!mo.is_object()) c.fail("mount", "expected an object of terms in degrees");
    for (const auto& [key, value] : mo.items()) {
      bool known = false;
      for (int t = 0; t < kMountTermCount; ++t) {
        if (key == std::string(mount_term_name(static_cast<MountTerm>(t))) + "_deg") {
          // Axis errors are arcminutes; 10° is no turntable tcal can model
          // with small rigorous terms (and CA near 90° has no inverse).
          const double v = c.degrees_within(value, key, kMaxMountTermDeg);
          cal.mount.term_rad[t] = deg_to_rad(v);
          known = true;
        }
      }
      if (!known) c.fail(key, "unknown mount term (known: " + mount_term_names() + ", each _deg)");
    }
  }
}

/// The lever arm (SPEC 5.2) and the `time` block (SPEC 5.1).
void read_lever_arm_and_time(const json& j, const Checker& c, Calibration& cal) {
  auto vector3 = [&](const char* key) {
    const json& v = j[key];
    if (!v.is_array() || v.size() != 3) c.fail(key, "expected 3 numbers");
    return Eigen::Vector3d(c.number(v[0], key), c.number(v[1], key), c.number(v[2], key));
  };
  if (j.contains("lever_arm_i_m")) {
    cal.lever_arm_i_m = vector3("lever_arm_i_m");
    if (cal.lever_arm_i_m.norm() > 1000.0)
      c.fail("lever_arm_i_m", "a lever arm over 1 km is not a turntable on a vehicle");
  }
  if (j.contains("lever_arm_sigma_m")) cal.lever_arm_sigma_m = vector3("lever_arm_sigma_m");
  if (j.contains("time")) {
    const json& t = j["time"];
    if (!t.is_object()) c.fail("time", "expected an object with 'latency_s'");
    for (const auto& [key, value] : t.items()) {
      if (key == "latency_s") {
        cal.latency_s = c.number(value, key);
        if (std::abs(cal.latency_s) > 10.0) c.fail(key, "a latency over 10 s is not a clock offset tcal can model");
      } else if (key == "latency_sigma_s") {
        cal.latency_sigma_s = c.number(value, key);
        if (*cal.latency_sigma_s < 0) c.fail(key, "a standard deviation cannot be negative");
      } else {
        c.fail(key, "unknown key in 'time' (known: latency_s, latency_sigma_s)");
      }
    }
  }
}

}  // namespace

Calibration parse_calibration(const std::string& text, const std::string& source) {
  const json j = parse_json(text, source);
  const Checker c(text, source);
  Calibration cal;
  cal.kind = read_kind(j, c, source);
  read_rotation(j, c, source, cal);
  read_mount(j, c, cal);
  read_lever_arm_and_time(j, c, cal);
  for (const auto& [key, value] : j.items())
    if (key != "format" && key != "version" && key != "kind" && key != "T_i_t" && key != "mount" &&
        key != "coarse" && key != "angles_deg" && key != "time" && key != "lever_arm_i_m" &&
        key != "lever_arm_sigma_m")
      cal.extra[key] = value;
  if (j.contains("coarse")) cal.extra["coarse"] = j["coarse"];
  return cal;
}

Calibration read_calibration(const std::string& path) {
  return parse_calibration(read_text_file(path), path);
}

std::string calibration_to_json(const Calibration& cal) {
  ordered_json j;
  j["format"] = kCalibrationFormat;
  j["version"] = kCalibrationVersion;
  j["kind"] = to_string(cal.kind);
  j["T_i_t"] = ordered_json::array();
  for (int r = 0; r < 3; ++r)
    j["T_i_t"].push_back({cal.T_i_t(r, 0), cal.T_i_t(r, 1), cal.T_i_t(r, 2)});
  const EulerRad e = matrix_to_euler(cal.T_i_t);
  j["angles_deg"] = {{"alpha", rad_to_deg(e.alpha_rad)},
                     {"beta", rad_to_deg(e.beta_rad)},
                     {"gamma", rad_to_deg(e.gamma_rad)}};
  ordered_json mount = ordered_json::object();
  for (int t = 0; t < kMountTermCount; ++t)
    mount[std::string(mount_term_name(static_cast<MountTerm>(t))) + "_deg"] =
        rad_to_deg(cal.mount.term_rad[t]);
  j["mount"] = mount;
  ordered_json coarse = cal.extra.contains("coarse") ? ordered_json(cal.extra["coarse"])
                                                     : ordered_json::object();
  if (cal.kind == CalibrationKind::coarse) {
    coarse["delta_pitch_deg"] = cal.delta_pitch_deg;
    coarse["delta_roll_deg"] = cal.delta_roll_deg;
  }
  if (!coarse.empty()) j["coarse"] = coarse;
  if (cal.latency_s != 0.0 || cal.latency_sigma_s) {
    ordered_json t = {{"latency_s", cal.latency_s}};
    if (cal.latency_sigma_s) t["latency_sigma_s"] = *cal.latency_sigma_s;
    j["time"] = t;
  }
  if (!cal.lever_arm_i_m.isZero() || cal.lever_arm_sigma_m)
    j["lever_arm_i_m"] = {cal.lever_arm_i_m.x(), cal.lever_arm_i_m.y(), cal.lever_arm_i_m.z()};
  if (cal.lever_arm_sigma_m)
    j["lever_arm_sigma_m"] = {cal.lever_arm_sigma_m->x(), cal.lever_arm_sigma_m->y(),
                              cal.lever_arm_sigma_m->z()};
  for (const auto& [key, value] : cal.extra.items())
    if (key != "coarse") j[key] = value;
  return j.dump(2) + "\n";
}

void write_calibration(const Calibration& cal, const std::string& path) {
  write_file_atomically(path, calibration_to_json(cal));
}

}  // namespace tcal

namespace tcal {
namespace {

using ordered_json = nlohmann::ordered_json;

ordered_json matrix_json(const Eigen::MatrixXd& m, double scale) {
  ordered_json j = ordered_json::array();
  for (int r = 0; r < m.rows(); ++r) {
    ordered_json row = ordered_json::array();
    for (int c = 0; c < m.cols(); ++c) row.push_back(m(r, c) * scale);
    j.push_back(row);
  }
  return j;
}

ordered_json provenance_json(const Provenance& p) {
  ordered_json j = {{"tool", std::string("tcal ") + kVersion}, {"command", p.command}};
  if (!p.input.empty()) j["input"] = p.input;
  if (!p.input_sha256.empty()) j["input_sha256"] = p.input_sha256;
  j["time_utc"] = p.time_utc.empty() ? utc_now_iso8601() : p.time_utc;
  return j;
}

/// `parameters`: block → name → value, σ, fitted, unit.
ordered_json parameters_json(const ParameterSet& ps) {
  ordered_json j = ordered_json::object();
  for (const auto& p : ps.parameters) {
    if (!p.fitted && p.value == 0.0) continue;  // an absent term is a zero term
    j[p.block][p.name] = {{"value", p.value}, {"sigma", p.sigma}, {"unit", p.unit},
                          {"fitted", p.fitted}};
  }
  return j;
}

ordered_json status_json(const SolverStatus& s) {
  return {{"converged", s.converged()},
          {"termination", termination_name(s.termination)},
          {"iterations", s.iterations},
          {"message", s.message}};
}

/// The excluded sightings' ids, at most kListed of them (the residuals CSV
/// has them all).
ordered_json excluded_json(const FineResult& r) {
  constexpr std::size_t kListed = 100;
  ordered_json ids = ordered_json::array();
  for (const auto& x : r.residuals)
    if (x.outlier && ids.size() < kListed) ids.push_back(x.id);
  return ids;
}

ordered_json fit_json(const FineResult& r, std::size_t sightings) {
  ordered_json fitted = ordered_json::array();
  for (const auto& d : kMountTermTable)
    if (r.terms_fitted[static_cast<int>(d.id)]) fitted.push_back(d.name);
  ordered_json fit = {{"method", to_string(r.method)},
                      {"robust", r.robust},
                      {"sightings", sightings},
                      {"used", r.used},
                      {"excluded_count", r.excluded},
                      {"excluded", excluded_json(r)},
                      {"rms_residual_deg", r.rms_deg},
                      {"chi2", r.chi2},
                      {"dof", r.dof},
                      {"reduced_chi2", r.dof > 0 ? r.chi2 / r.dof : 0.0},
                      {"status", status_json(r.status)},
                      {"serial_correlation",
                       {{"correlation_time_sightings", r.correlation_time},
                        {"lags", r.correlation_lags}}},
                      {"terms_fitted", fitted},
                      {"term_selection", r.term_selection_log},
                      {"warnings", r.warnings}};
  ordered_json priors = ordered_json::object();
  for (const auto& d : kMountTermTable) {
    const int t = static_cast<int>(d.id);
    if (r.terms_fitted[t] && r.term_prior_deg[t] > 0)
      priors[d.name] = {{"sigma_deg", r.term_prior_deg[t]},
                        {"determined_by", r.term_prior_dominates[t] ? "prior" : "data"}};
  }
  if (!priors.empty()) fit["term_priors"] = priors;
  if (r.held_out_rms_deg) fit["held_out_rms_deg"] = *r.held_out_rms_deg;
  if (const auto& mr = r.model_review) {
    const auto candidate = [](const ModelReview::Candidate& c) {
      return ordered_json{{"terms", c.terms},
                          {"press", c.press},
                          {"held_out_rms_deg", c.held_out_rms_deg}};
    };
    fit["model_review"] = {
        {"criterion", "leave-one-out prediction error (capped PRESS); the physical terms together "
                      "taken for a gain above its standard error"},
        {"selected", candidate(mr->selected)},
        {"all_physical", candidate(mr->all_physical)},
        {"gain", mr->gain},
        {"gain_sigma", mr->gain_sigma},
        {"chosen", mr->took_all_physical ? "all_physical" : "selected"},
        {"reason", mr->reason}};
  }
  if (r.eq11_matrix) {
    fit["eq11_matrix"] = matrix_json(*r.eq11_matrix, 1.0);
    fit["eq11_orthogonality_error"] = *r.eq11_orthogonality_error;
  }
  return fit;
}

ordered_json uncertainty_json(const FineResult& r) {
  const double d2 = rad_to_deg(1.0) * rad_to_deg(1.0);
  const Eigen::Vector3d sig = r.angles_covariance.diagonal().cwiseMax(0).cwiseSqrt();
  return {{"angles_sigma_deg",
           {{"alpha", rad_to_deg(sig[0])}, {"beta", rad_to_deg(sig[1])}, {"gamma", rad_to_deg(sig[2])}}},
          {"angles_covariance_deg2", matrix_json(r.angles_covariance, d2)},
          {"rotation_covariance_deg2", matrix_json(r.rotation_covariance(), d2)},
          {"predicted_pointing_sigma_deg", r.predicted_pointing_sigma_deg},
          {"predicted_pointing_domain",
           {{"elevation_deg", {r.pointing_elevations_deg[0], r.pointing_elevations_deg[1]}},
            {"azimuth_deg", {r.pointing_azimuths_deg[0], r.pointing_azimuths_deg[1]}},
            {"note", "encoder angles of the used sightings (azimuth arc clockwise); the "
                     "prediction says nothing outside them"}}}};
}

}  // namespace

TpointAxis tpoint_equivalent(const Eigen::Matrix3d& T_i_t) {
  // The azimuth axis (t's Z) in n is the third row of T_n_t; eq. 3's α is
  // the encoder azimuth minus the true one for a level mount. In the
  // azimuth of TPOINT data files (south = 0, east = 90, read by
  // tpoint.hpp) the index and the north-south tilt change sign, the
  // east-west tilt does not (docs/mount-model.md; checked against TPOINT's
  // own fit of the MMT run to 0.01″).
  const Eigen::Vector3d z_n = T_i_t.row(2).transpose();
  const EulerRad e = matrix_to_euler(T_i_t);
  TpointAxis t;
  t.IA_deg = -rad_to_deg(e.alpha_rad);
  t.AN_deg = -rad_to_deg(std::asin(std::clamp(z_n.y(), -1.0, 1.0)));
  t.AW_deg = -rad_to_deg(std::asin(std::clamp(z_n.x(), -1.0, 1.0)));
  return t;
}

Calibration fine_calibration_file(const FineResult& r, const FineOptions& o,
                                  std::size_t sightings, const Provenance& p) {
  Calibration cal = r.calibration;
  cal.kind = CalibrationKind::fine;
  const ParameterSet& ps = r.parameters;
  cal.extra["parameters"] = parameters_json(ps);
  cal.extra["covariance"] = {{"parameters", ps.fitted_names()},
                             {"unit", "deg^2"},
                             {"matrix", matrix_json(ps.covariance, 1.0)}};
  cal.extra["correlation"] = {{"parameters", ps.fitted_names()},
                              {"matrix", matrix_json(ps.correlation(), 1.0)}};
  cal.extra["uncertainty"] = uncertainty_json(r);
  cal.extra["fit"] = fit_json(r, sightings);
  cal.extra["noise_model"] = to_json(r.noise_used);
  cal.extra["noise_estimation"] = {
      {"method", r.noise_method},
      {"given", to_json(r.noise_given)},
      {"variance_factors", {{"ins_attitude", r.noise_factor[0]}, {"line_of_sight", r.noise_factor[1]}}},
      {"redundancy", {{"ins_attitude", r.noise_redundancy[0]}, {"line_of_sight", r.noise_redundancy[1]}}}};
  if (!r.noise_positions.note.empty()) {
    auto& ne = cal.extra["noise_estimation"];
    const PositionNoise& pn = r.noise_positions;
    if (pn.factor > 0) {
      ne["variance_factors"]["positions"] = pn.factor;
      ne["redundancy"]["positions"] = pn.redundancy;
    }
    ne["positions"] = {{"apart", pn.factor > 0}, {"note", pn.note}};
    if (pn.likelihood_ratio > 0) ne["positions"]["likelihood_ratio"] = pn.likelihood_ratio;
  }
  (void)o;
  if (r.fixed_mount) {
    const TpointAxis t = tpoint_equivalent(cal.T_i_t);
    cal.extra["tpoint_equivalent"] = {{"IA_deg", t.IA_deg}, {"AN_deg", t.AN_deg}, {"AW_deg", t.AW_deg}};
  }
  cal.extra["provenance"] = provenance_json(p);
  return cal;
}

Calibration coarse_calibration_file(const CoarseResult& r, const CoarseInput& in,
                                    const CoarseFileInfo& info, const Provenance& p) {
  Calibration cal = coarse_calibration(r);
  const CoarseAccuracy acc = coarse_accuracy(info.level, info.heading_tolerance_deg, info.fov_deg);
  cal.extra["coarse"] = {
      {"alpha0_deg", r.alpha0_deg},
      {"pitch_t_deg", r.pitch_t_deg},
      {"roll_t_deg", r.roll_t_deg},
      {"elevation_index_deg", r.elevation_index_deg},
      {"encoder_el_deg", in.encoder_el_deg},
      {"ins_pitch_deg", in.ins_pitch_deg},
      {"ins_roll_deg", in.ins_roll_deg},
      {"level_readings_deg", {in.readings.az0_deg, in.readings.az180_deg, in.readings.az90_deg}},
      {"level_unit", info.level_unit},
      {"level_digit_mm_per_m", info.level.digit_mm_per_m},
      {"level_resolution_deg", info.level.resolution_deg()},
      {"small_angle",
       {{"alpha0_deg", r.alpha0_small_deg},
        {"pitch_t_deg", r.pitch_t_small_deg},
        {"roll_t_deg", r.roll_t_small_deg}}},
      {"heading_calibrated", false},
      {"azimuth_search_band_deg", acc.azimuth_search_band_deg},
      {"elevation_sigma_deg", acc.elevation_sigma_deg},
      {"elevation_max_error_deg", acc.elevation_max_error_deg},
      {"status", status_json(r.status)}};
  cal.extra["provenance"] = provenance_json(p);
  return cal;
}

void write_residuals_csv(const FineResult& r, std::ostream& out) {
  CsvWriter w(out);
  w.write_row({"id", "line", "residual_az_deg", "residual_el_deg", "residual_deg", "normalized",
               "outlier"});
  for (const auto& x : r.residuals)
    w.write_row({x.id, std::to_string(x.line), format_fixed(x.az_deg), format_fixed(x.el_deg),
                 format_fixed(x.total_deg), format_fixed(x.normalized, 6), x.outlier ? "1" : "0"});
}

}  // namespace tcal
