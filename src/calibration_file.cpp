// The calibration file from a fit's result (calibration_file.hpp).
#include "tcal/calibration_file.hpp"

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
#include "tcal/json_file.hpp"
#include "tcal/version.hpp"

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
