#pragma once
// Internal to the fine calibration (src/fine*.cpp): the prepared sightings,
// the parameter blocks, the residual and its whitening, and one solve.
//
// Conventions (fine.hpp): a sighting k gives the target direction in the INS
// frame, i_k = T_n_i(H_k, P_k, R_k) u(A_nk, E_nk), and the measured LOS in t
// from the encoders through the mount model, w_k; the residual is
// E_k (T_i_t i_k − w_k): predicted minus measured LOS in the tangent plane at
// the measured LOS, rows (azimuth × cos E, elevation), radians inside.
#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <string>
#include <vector>

#include "tcal/fine.hpp"
#include "tcal/mount_model.hpp"
#include "tcal/noise_model.hpp"
#include "tcal/parameter_block.hpp"
#include "tcal/sightings.hpp"

namespace tcal::fine_detail {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Terms = std::array<double, kMountTermCount>;
using TermMask = std::array<bool, kMountTermCount>;

/// Groups of the noise model whose scale the fit estimates (variance
/// components): the INS attitude (heading, pitch, roll) and the line of
/// sight (tracker, encoders, target angles or positions). Within a group
/// the given figures fix the ratios; between groups only the data do.
enum NoiseGroup { kInsGroup = 0, kLosGroup = 1 };
inline constexpr int kNoiseGroups = 2;
/// Variance factors of the groups: Σ_k = Σ_g θ_g Q_{k,g}, Q at the given noise.
struct NoiseScale {
  std::array<double, kNoiseGroups> theta{1.0, 1.0};
};

/// One sighting prepared for the fit.
struct Obs {
  const Sighting* s = nullptr;
  Vec3 u_i;  // target direction in i: T_n_i u_n
  /// ∂u_i per radian of INS heading, pitch, roll, and of the target moved
  /// east and up on the sky: fixed by the data, so computed once.
  Eigen::Matrix<double, 3, 5> G;
  double az = 0, el = 0;          // encoder readings, rad
  Eigen::Matrix<double, 2, 3> E;  // rows: tangent basis (az, el) at the measured LOS
  double sigma_target = 0;        // rad, each axis on the sky
  /// Residual covariance of each noise group at the given figures.
  std::array<Eigen::Matrix2d, kNoiseGroups> Q{Eigen::Matrix2d::Zero(), Eigen::Matrix2d::Zero()};
  Eigen::Matrix2d W = Eigen::Matrix2d::Identity();  // whitening: W Σ Wᵀ = I

  /// The measured LOS under `terms` and its derivatives in encoder az, el,
  /// cached for the last terms asked for: the fit evaluates them for fixed
  /// terms far more often than the terms change, and each costs trig.
  struct Measured {
    Vec3 w = Vec3::Zero();
    Eigen::Matrix<double, 3, 2> dw = Eigen::Matrix<double, 3, 2>::Zero();
  };
  const Measured& measured(const Terms& terms) const;

 private:
  mutable Terms cached_terms_ = nan_terms();
  mutable Measured cached_;
  static Terms nan_terms();
};

std::vector<Obs> prepare(const std::vector<Sighting>& sightings, const NoiseModel& nm);

/// The parameter blocks of the fit. Each block is declared once, in
/// block_table(): its name, unit, the names of its parameters and where
/// its values live; everything that reports parameters walks that table.
struct Params {
  std::array<double, 4> q{0, 0, 0, 1};  // block T_i_t: Eigen quaternion (x, y, z, w)
  Terms terms{};                        // block mount: every term, fitted or fixed
  Mat3 R() const { return Eigen::Quaterniond(q[3], q[0], q[1], q[2]).toRotationMatrix(); }
  void set_R(const Mat3& R);
};

/// One scalar of the parameter blocks, as the fit sees it.
struct FreeParameter {
  const char* block;
  std::string name;
  const char* unit;
  double to_unit;  // internal (rad) → unit
};
/// The fitted parameters in covariance order: the rotation's tangent
/// (rot_x, rot_y, rot_z), then the fitted terms in table order.
std::vector<FreeParameter> free_parameters(const TermMask& fitted);
/// Every parameter (fixed ones too) with values and 1σ from `cov`.
ParameterSet parameter_set(const Params& p, const TermMask& fitted, const Eigen::MatrixXd& cov);

/// Tangent δ of Ceres' EigenQuaternionManifold is half the rotation angle:
/// q' = [cos|δ|, sin|δ| δ/|δ|] ⊗ q, a rotation of 2δ applied on the left.
constexpr double kTangentToRotation = 2.0;

/// Unwhitened residual (radians) for any scalar: rotation `q` (x, y, z, w)
/// and the full term vector.
template <typename T>
void residual_t(const Obs& o, const T* q, const T* terms, T* r) {
  const Eigen::Quaternion<T> Q(q[3], q[0], q[1], q[2]);
  const Eigen::Matrix<T, 3, 1> v = Q * o.u_i.cast<T>();
  T w[3];
  mount_los(terms, T(o.az), T(o.el), w);
  const Eigen::Matrix<T, 3, 1> d(v[0] - w[0], v[1] - w[1], v[2] - w[2]);
  r[0] = o.E.row(0).cast<T>().dot(d);
  r[1] = o.E.row(1).cast<T>().dot(d);
}

/// Residual of `o` for the rotation `R` = T_i_t and the mount terms.
Eigen::Vector2d residual_of(const Obs& o, const Mat3& R, const Terms& terms);
/// Squared Mahalanobis length of the residual under the current whitening.
double normalized2(const Obs& o, const Mat3& R, const Terms& terms);
/// Recomputes each sighting's group covariances at `p` from the noise model
/// and its whitening under the variance factors `scale`.
void update_whitening(std::vector<Obs>& obs, const Params& p, const NoiseModel& nm,
                      const NoiseScale& scale);
/// Whitening only, from the stored group covariances (after a new scale).
void rescale_whitening(std::vector<Obs>& obs, const NoiseScale& scale);

/// ∂residual/∂(fitted parameters) of one sighting (2 × free count, radians),
/// by automatic differentiation, the rotation through the manifold tangent.
Eigen::MatrixXd residual_jacobian(const Obs& o, const Params& p, const TermMask& fitted);

/// Least squares over the masked sightings (Cauchy loss when `robust_loss`),
/// Ceres with the rotation on its quaternion manifold and the fitted terms
/// free. With `optimize` false only the covariance at `p` is computed.
/// Returns the solver's status; `cov` (if given) receives the covariance of
/// free_parameters(fitted) in internal units, or is emptied when singular.
SolverStatus solve(const std::vector<Obs>& obs, const std::vector<bool>& mask,
                   const TermMask& fitted, bool robust_loss, Params& p, Eigen::MatrixXd* cov,
                   bool optimize = true);

/// Weighted SVD (Wahba) rotation over the sightings `idx`.
Mat3 weighted_svd_rotation(const std::vector<Obs>& obs, const std::vector<std::size_t>& idx,
                           const Terms& terms, bool* ok = nullptr);

/// A fit with one set of fitted terms.
struct Fit {
  Params p;
  TermMask fitted{};
  std::vector<bool> inlier;
  SolverStatus status;
  double chi2 = 0;         // over the inliers
  double capped_chi2 = 0;  // Σ min(d², cut) over all: comparable across fits
  Eigen::MatrixXd cov;     // free_parameters(fitted) order, internal units
  bool cov_ok = false;
  NoiseScale scale;        // the variance factors the fit used
  std::string noise_method = "given";
  std::array<double, kNoiseGroups> noise_redundancy{0.0, 0.0};
  std::size_t consensus = 0;  // sightings the robust start found consistent
};

/// How the noise scale was found (fine_noise.cpp).
struct NoiseEstimate {
  NoiseScale scale;
  std::string method;  // "variance components", "common factor", "given"
  std::array<double, kNoiseGroups> redundancy{0.0, 0.0};
};
/// Estimates the variance factors from the inliers of `f` at its parameters
/// (Förstner's iterative variance-component estimation; a common factor
/// when a group's redundancy is too small to tell it from the other; the
/// given noise when the whole redundancy is).
NoiseEstimate estimate_noise(std::vector<Obs>& obs, const Fit& f);
/// Robust common factor from the median normalised residual (χ²₂'s median
/// is 2 ln 2), for the start before any sighting is excluded.
NoiseScale median_scale(const std::vector<Obs>& obs, const Params& p, NoiseScale s);

/// Robust or plain fit (robust_fit.cpp). Without `warm`, starts from the
/// weighted SVD (or the consensus start when robust); with `warm`, from that
/// fit's parameters.
Fit run_fit(std::vector<Obs>& obs, const FineOptions& opt, const TermMask& fitted, bool ml,
            const Fit* warm = nullptr, bool estimate_scale = true);

/// Whether the data can carry term `t`: its basis stays within
/// ±kMaxTermBasis at every sighting (fine_terms.cpp).
bool term_supported(const std::vector<Obs>& obs, MountTerm t);

/// Forward selection of mount terms by BIC and significance (fine_terms.cpp).
Fit select_terms(std::vector<Obs>& obs, const FineOptions& opt, Fit start,
                 std::vector<std::string>& log);

/// Fills the uncertainty of `out` from the fit (fine_covariance.cpp).
void fill_uncertainty(FineResult& out, const std::vector<Obs>& obs, const Fit& f);

/// Geometry checks and warnings before the fit (fine_diagnostics.cpp);
/// throws tcal::ModelError for data that determine no rotation.
void check_geometry(const std::vector<Obs>& obs, std::vector<std::string>& warnings);
/// Warnings after the fit: correlations, weak rotation, χ² against the noise.
void fit_warnings(FineResult& out);
/// Refuses (tcal::ModelError) a fit no calibration can come from: a
/// consensus of less than half the sightings, no redundancy, or parameters
/// the sightings do not determine (fine_diagnostics.cpp).
void refuse_hopeless(const std::vector<Obs>& obs, const Fit& f);

/// Residual table and summary of `f` into `out`.
void fill_residuals(FineResult& out, const std::vector<Obs>& obs, const Fit& f);

std::vector<std::size_t> indices_of(const std::vector<bool>& mask);
int count_fitted(const TermMask& m);

}  // namespace tcal::fine_detail
