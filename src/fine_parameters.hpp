#pragma once
// Internal to the fine calibration: what a fit estimates (the parameter
// blocks, the free set, the noise groups' variance factors, term priors)
// and the rotation's update on Ceres' quaternion manifold. Radians inside.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "fine_sightings.hpp"
#include "tcal/parameter_block.hpp"

namespace tcal::fine_detail {

/// The parameters a fit estimates beyond the rotation (always free): the
/// mount terms marked, the latency, the lever arm. All of them share one
/// packed block of the cost, in this order (terms in table order, latency,
/// lever x, y, z).
struct FreeSet {
  TermMask terms{};
  bool latency = false;
  bool lever_arm = false;
  /// Size of the packed block.
  int extra() const { return count_fitted(terms) + (latency ? 1 : 0) + (lever_arm ? 3 : 0); }
  /// Every free scalar: the rotation's three and the packed block.
  int count() const { return 3 + extra(); }
  /// Whether the target direction in i depends on the free parameters.
  bool moves_direction() const { return latency || lever_arm; }
  bool operator==(const FreeSet&) const = default;
};

/// Variance factors of the groups: Σ_k = Σ_g θ_g Q_{k,g}, Q at the given noise.
/// The line-of-sight group holds the targets' position error (vehicle GNSS
/// and target survey, ∝ 1/range) beside the angular ones; when the data
/// tell the two apart (fine_noise.cpp), the position share Qp_k has its own
/// factor: Σ_k = θ_INS Q_INS + θ_LOS (Q_LOS − Qp) + θ_pos Qp.
struct NoiseScale {
  std::array<double, kNoiseGroups> theta{1.0, 1.0};
  /// θ_pos; 0: none of its own (the positions share θ_LOS).
  double position = 0;
  /// Every factor times `c` (the ratios kept).
  void scale_by(double c) {
    for (double& t : theta) t *= c;
    position *= c;
  }
  bool operator==(const NoiseScale&) const = default;
};

/// The parameter blocks of the fit. Each block is declared once, in
/// block_table(): its name, unit, the names of its parameters and where
/// its values live; everything that reports parameters walks that table.
struct Params {
  std::array<double, 4> q{0, 0, 0, 1};  // block T_i_t: Eigen quaternion (x, y, z, w)
  Terms terms{};                        // block mount: every term, fitted or fixed
  double latency_s = 0.0;               // block time
  std::array<double, 3> lever_i_m{0, 0, 0};  // block lever_arm (frame i)
  Mat3 R() const { return Eigen::Quaterniond(q[3], q[0], q[1], q[2]).toRotationMatrix(); }
  void set_R(const Mat3& R);
};
/// The parameters before any fit: the seed terms, the given (or zero)
/// latency and the given lever arm, identity rotation.
Params start_params(const FineOptions& opt);

/// One scalar of the parameter blocks, as the fit sees it.
struct FreeParameter {
  const char* block;
  std::string name;
  const char* unit;
  double to_unit;  // internal (rad) → unit
};
/// The fitted parameters in covariance order: the rotation's tangent
/// (rot_x, rot_y, rot_z), then the packed block (FreeSet).
std::vector<FreeParameter> free_parameters(const FreeSet& fitted);
/// Every parameter (fixed ones too) with values and 1σ from `cov`; the
/// time and lever-arm blocks only when `with_time`/`with_lever` (a model
/// without rates or near targets has no use for them).
ParameterSet parameter_set(const Params& p, const FreeSet& fitted, const Eigen::MatrixXd& cov,
                           bool with_time, bool with_lever);

/// Tangent δ of Ceres' EigenQuaternionManifold is half the rotation angle:
/// q' = [cos|δ|, sin|δ| δ/|δ|] ⊗ q, a rotation of 2δ applied on the left.
constexpr double kTangentToRotation = 2.0;

/// x ⊞ Δ for the fitted parameters in free_parameters() order: the rotation
/// by Ceres' EigenQuaternionManifold::Plus (Δ's first three values the
/// tangent), the packed block by addition.
Params plus(const Params& p, const Eigen::VectorXd& delta, const FreeSet& fitted);

/// Gaussian priors on the mount terms (FineOptions::term_prior_deg): the
/// mean (the seed) and σ in rad, 0 for none.
struct TermPrior {
  Terms mean{};
  Terms sigma{};
};
/// The priors `opt` gives: finite σ > 0 of term_prior_deg (NaN and +inf are
/// none), centred on the seed.
TermPrior term_prior(const FineOptions& opt);

}  // namespace tcal::fine_detail
