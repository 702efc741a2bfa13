#pragma once
/// @file parameter_block.hpp
/// The estimated quantities of a calibration as named parameter blocks:
/// what a fit reports, keyed by block and parameter name, so that the
/// covariance, the correlations, the printed report and the calibration
/// file never depend on a parameter's position in some array.
///
/// Conventions: values, sigmas and covariances are in each parameter's unit
/// (`deg`, `s` or `m`: degrees at every interface). The rotation block
/// `T_i_t` is reported as the small rotation δθ = (rot_x, rot_y, rot_z) in
/// frame t that would correct the estimate, `T = exp([δθ]×) T̂`: its value
/// is 0 by construction and its covariance is that of the rotation error.
/// Blocks: `T_i_t` (rot_x, rot_y, rot_z), `mount` (the terms of
/// mount_model.hpp by TPOINT name), `time` (latency_s), `lever_arm`
/// (lever_x_m, lever_y_m, lever_z_m).

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

namespace tcal {

/// One scalar of the model.
struct Parameter {
  std::string block;  ///< "T_i_t", "mount", ...
  std::string name;   ///< "rot_x", "IE", ...
  std::string unit;   ///< "deg", "s", "m"
  double value = 0.0;
  double sigma = 0.0;  ///< 1σ; 0 when fixed
  bool fitted = false;
};

/// The parameters of a fit and the covariance of the fitted ones.
struct ParameterSet {
  /// Every parameter the model has, fixed or fitted, block by block.
  std::vector<Parameter> parameters;
  /// Covariance of the fitted parameters, in the order of fitted(), in
  /// their units (products of units off the diagonal).
  Eigen::MatrixXd covariance;

  /// The fitted parameters, in covariance order.
  std::vector<const Parameter*> fitted() const;
  std::vector<std::string> fitted_names() const;
  /// Position of a fitted parameter in the covariance, or nothing.
  std::optional<int> index(const std::string& name) const;
  /// The parameter of that name (fixed or fitted), or nullptr.
  const Parameter* find(const std::string& name) const;
  /// Covariance sub-matrix of the named fitted parameters (zero rows and
  /// columns for names that are not fitted).
  Eigen::MatrixXd covariance_of(const std::vector<std::string>& names) const;
  /// Correlation matrix of the fitted parameters (zero where a σ is 0).
  Eigen::MatrixXd correlation() const;
};

}  // namespace tcal
