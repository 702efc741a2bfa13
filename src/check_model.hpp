#pragma once
// The stored calibration as check() tests against it (check.hpp), shared by
// check_calibration() and the Monitor (monitor.hpp): the null's parameters
// and covariance, the correction's parameters and prior, the noise scale,
// one sighting's whitened terms and the correction fit from accumulated
// information.
//
// Conventions: internal units (rad, the rotation as the tangent δ of
// Ceres' quaternion manifold, fine_parameters.hpp); CheckParameter in the
// file's units (deg, s, m).
#include <Eigen/Dense>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "fine_fit.hpp"
#include "tcal/check.hpp"

namespace tcal::check_detail {

/// What a check tests against, from the calibration and its uncertainty.
struct CheckModel {
  fine_detail::FreeSet ext;  ///< the correction's parameters
  std::vector<fine_detail::FreeParameter> fp;
  std::vector<bool> extra_term;  ///< by MountTerm: added with its tolerance prior
  Eigen::MatrixXd C0;            ///< stored covariance (excluded sightings counted), internal units
  Eigen::MatrixXd Cx;            ///< the correction's prior: C0 and the extra terms' tolerance
  fine_detail::Params p;
  fine_detail::NoiseScale scale;
  StoredUncertainty sx;  ///< `u` with the redundancies grown for the excluded
  double excluded_scale = 1.0;
  int size() const { return static_cast<int>(fp.size()); }
};

/// The model of `cal` and `su` under `opt`; notes for the excluded
/// sightings appended to `notes`. Throws tcal::InputError for an unknown
/// extra term.
CheckModel check_model(const Calibration& cal, const StoredUncertainty& su, const CheckOptions& opt,
                       std::vector<std::string>& notes);

/// One whitened sighting: A = W J (2 × u), e = W r, and its squared
/// normalised residual rᵀ (Σ + J C0 Jᵀ)⁻¹ r.
struct SightingTerms {
  Eigen::Matrix<double, 2, Eigen::Dynamic> A;
  Eigen::Vector2d e;
  double normalized2 = 0.0;
};
/// The terms of a prepared, whitened sighting `o` (R = m.p.R()).
SightingTerms sighting_terms(const CheckModel& m, const fine_detail::Obs& o,
                             const Eigen::Matrix3d& R);

/// The correction fit from the information F = Σ AᵀA and b = Σ Aᵀe:
/// min |e + A δ|² + δᵀ Cx⁻¹ δ, each parameter with its z under the null and
/// the sightings' own step (CheckParameter); `moved_most` the index of the
/// largest |z|. A note when F alone is singular. `P` receives the posterior
/// covariance and `delta` the correction (internal units) when given.
std::vector<CheckParameter> correction_of(const CheckModel& m, const Eigen::MatrixXd& F,
                                          const Eigen::VectorXd& b,
                                          std::optional<std::size_t>& moved_most,
                                          std::vector<std::string>& notes,
                                          Eigen::MatrixXd* P_out = nullptr,
                                          Eigen::VectorXd* delta_out = nullptr);

/// A parameter of a correction as the event and result JSON give it in
/// short: name, unit, moved, sigma, z, step, step_sigma.
nlohmann::ordered_json parameter_json(const CheckParameter& p);
/// parameter_json() of `correction[*moved_most]`, or null.
nlohmann::ordered_json moved_most_json(const std::vector<CheckParameter>& correction,
                                       const std::optional<std::size_t>& moved_most);

}  // namespace tcal::check_detail
