#pragma once
/// @file fine.hpp
/// Field fine calibration of `T_i_t` (paper sections 4 and 6.2) and, beyond
/// the paper, its optimal and robust estimation with uncertainty.
///
/// Conventions: a sighting k gives the target direction in the INS frame,
/// `i_k = T_n_i(H_k, P_k, R_k) u(A_nk, E_nk)` (eq. 7, 4), and the LOS in the
/// turntable frame from the encoders, `t_k = v_t(A_tk, E_tk)` (eq. 4 or the
/// mount model); the calibration is the rotation with `t_k ≈ T_i_t i_k`
/// (eq. 10). Residuals are the predicted minus the measured LOS, in the
/// tangent plane at the measured LOS: (azimuth × cos E, elevation), degrees.

#include <array>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "tcal/calibration.hpp"
#include "tcal/noise_model.hpp"
#include "tcal/parameter_block.hpp"
#include "tcal/sightings.hpp"
#include "tcal/solver_status.hpp"

namespace tcal {

enum class FineMethod {
  paper,  ///< eq. 11 on exactly three sightings
  svd,    ///< weighted SVD solution of Wahba's problem
  ml      ///< maximum likelihood (Levenberg–Marquardt) from the SVD start: the default
};
/// "ml" (or "default"), "svd", "paper" (or "eq11"); throws
/// tcal::InputError naming `flag` otherwise.
FineMethod parse_fine_method(const std::string& s, const std::string& flag = "--method");
const char* to_string(FineMethod m);

/// Which mount terms the fit estimates (mount_model.hpp): none, every term
/// of the table, a given list, or automatic forward selection over the table.
enum class TermSelection { none, all, list, automatic };
/// Parses `auto`, `none`, `all` or a comma-separated list of term names;
/// throws tcal::InputError naming `flag` otherwise.
void parse_term_selection(const std::string& text, TermSelection& sel,
                          std::array<bool, kMountTermCount>& list, const std::string& flag);

/// Parses `TERM=DEG` (a prior σ in degrees, in (0, 90]) or `TERM=none` (no
/// prior) into `prior` (FineOptions::term_prior_deg); throws
/// tcal::InputError naming `flag` otherwise, or for a term given twice
/// (`seen` tracks the terms already given).
void parse_term_prior(const std::string& text, std::array<double, kMountTermCount>& prior,
                      std::array<bool, kMountTermCount>& seen, const std::string& flag);

/// The review of the selected terms by their prediction error (issue 24):
/// the selection's model and the one with every physical term the
/// sightings carry, each with its leave-one-out figures, and the choice.
struct ModelReview {
  struct Candidate {
    std::vector<std::string> terms;  ///< the mount terms fitted
    double press = 0;                ///< Σ capped squared normalised leave-one-out residuals
    double held_out_rms_deg = 0;     ///< RMS pointing error at each inlier, fitted without it
  };
  Candidate selected, all_physical;
  double gain = 0, gain_sigma = 0;  ///< press(selected) − press(all_physical) and its σ
  bool took_all_physical = false;
  std::string reason;
};

struct FineOptions;
/// parse_term_prior() of each of `specs` into `opt`, then refuses a prior on
/// a term `opt` does not fit (with `opt.terms` a list without it, or none):
/// the one check of `tcal fine --term-prior` and the Python `term_prior`.
void apply_term_priors(const std::vector<std::string>& specs, FineOptions& opt,
                       const std::string& flag);

struct FineOptions {
  FineMethod method = FineMethod::ml;
  NoiseModel noise;
  /// Robust estimation: consensus start, Cauchy loss, then exclusion of the
  /// sightings whose normalised residual fails the χ² test.
  bool robust = true;
  /// χ²(2 dof) threshold of the residual test; 13.8155 is the 99.9 % point.
  double outlier_chi2 = 13.815510557964274;
  TermSelection terms = TermSelection::none;
  std::array<bool, kMountTermCount> term_list{};  ///< for TermSelection::list
  /// Values of the terms that are not estimated (and the start of those
  /// that are), e.g. IE from a coarse calibration.
  MountModel mount_seed;
  /// Gaussian priors on mount terms (issue 24): σ in degrees, centred on
  /// `mount_seed`; a term with a prior is fitted with it (with `terms`
  /// automatic always, with a list only if listed), the fit is the
  /// posterior mode and its covariance the posterior's. NaN (not given) and
  /// +inf: no prior; a finite σ in [1e-9, 90]: that prior.
  std::array<double, kMountTermCount> term_prior_deg = nan_terms();
  static constexpr std::array<double, kMountTermCount> nan_terms() {
    std::array<double, kMountTermCount> a{};
    for (double& x : a) x = std::numeric_limits<double>::quiet_NaN();
    return a;
  }
  unsigned seed = 1;  ///< for the consensus sampling of large data sets
  /// Estimate the noise scale from the data (variance components of the
  /// INS-attitude and line-of-sight groups; `noise` then fixes only the
  /// ratios within a group). Off: `noise` is taken as given.
  bool estimate_noise = true;
  /// Latency (INS time − turntable time, s, SPEC 5.1). Given: the sightings
  /// are taken at it (attitude_at()). Not given: estimated by ml when the
  /// sightings carry INS rates and the rates determine it, else 0.
  std::optional<double> latency_s;
  /// The lever arm the sightings' position targets were read with (frame
  /// i, m, SPEC 5.2): known, or the start of its estimate.
  Eigen::Vector3d lever_arm_i_m = Eigen::Vector3d::Zero();
  /// Estimate the lever arm (ml only; needs targets at a finite range, i.e.
  /// positions, spread in direction).
  bool estimate_lever_arm = false;
};

struct SightingResidual {
  std::string id;
  std::size_t line = 0;
  double az_deg = 0.0;      ///< azimuth residual × cos E (arc on the sky)
  double el_deg = 0.0;
  double total_deg = 0.0;
  double normalized = 0.0;  ///< Mahalanobis length under the noise model
  bool outlier = false;
};

/// The targets' position error estimated apart from the rest of the line of
/// sight's, which the fit does when the sightings have targets at a range
/// (positions) and the data reject the given ratio (docs/fine-calibration.md).
struct PositionNoise {
  /// The positions' variance factor (of position_m²; the noise used has the
  /// given position_m times its root) when apart; 0 when they share the
  /// line of sight's.
  double factor = 0;
  double redundancy = 0;  ///< their share of the redundancy, when apart
  /// The likelihood-ratio statistic against the given ratio (χ²₁; apart
  /// above 10.83, p = 0.001), when it was computed.
  double likelihood_ratio = 0;
  /// Why they are or are not apart; empty without targets at a range.
  std::string note;
};

struct FineResult {
  Calibration calibration;  ///< kind fine, `T_i_t` and the mount terms
  FineMethod method = FineMethod::ml;
  /// Every parameter by block and name, with the covariance of the fitted
  /// ones (degrees: rot_x, rot_y, rot_z of T_i_t, then the fitted terms).
  ParameterSet parameters;
  /// Covariance of eq. 3's (α, β, γ) of `T_i_t`, rad².
  Eigen::Matrix3d angles_covariance = Eigen::Matrix3d::Zero();
  std::array<bool, kMountTermCount> terms_fitted{};
  /// The prior σ each fitted term had (degrees; 0: none), given or
  /// estimated (FineOptions::term_prior_deg), and whether the prior
  /// determined the term more than the data did (its prior information
  /// exceeds the data's, after the other parameters).
  std::array<double, kMountTermCount> term_prior_deg{};
  std::array<bool, kMountTermCount> term_prior_dominates{};
  bool latency_fitted = false;    ///< calibration.latency_s estimated (σ in latency_sigma_s)
  bool lever_arm_fitted = false;  ///< calibration.lever_arm_i_m estimated
  std::vector<SightingResidual> residuals;
  std::size_t used = 0;
  std::size_t excluded = 0;
  double rms_deg = 0.0;       ///< RMS total residual of the used sightings
  double chi2 = 0.0;          ///< Σ normalised² over the used sightings
  int dof = 0;
  SolverStatus status;
  /// RMS over the used sightings of the 1σ pointing error the calibration's
  /// own uncertainty causes (sensor noise not included).
  double predicted_pointing_sigma_deg = 0.0;
  /// Where that prediction holds: the encoder elevations of the used
  /// sightings (lowest, highest) and the arc of encoder azimuths they cover
  /// (from, to, clockwise; 0 and 360 when no gap between them exceeds 30°).
  /// Outside, the terms the data could not separate may point differently,
  /// and the prediction says nothing there.
  std::array<double, 2> pointing_elevations_deg{0.0, 0.0};
  std::array<double, 2> pointing_azimuths_deg{0.0, 360.0};
  /// Eq. 11 only: ‖RᵀR − I‖ of the raw eq. 11 matrix (written out as its
  /// nearest rotation).
  std::optional<double> eq11_orthogonality_error;
  std::optional<Eigen::Matrix3d> eq11_matrix;
  std::vector<std::string> warnings;
  std::vector<std::string> term_selection_log;
  /// The review of the selected terms, when it ran (ModelReview).
  std::optional<ModelReview> model_review;
  /// RMS pointing error at the sightings (inliers), each predicted by the
  /// fit without it (leave-one-out, from the hat matrix: first order in
  /// the parameters' change); what a user's pointing at other targets in
  /// the same directions can expect, the noise of the sightings included.
  /// Not computed above 5000 sightings nor for serially correlated ones (a
  /// track: the neighbours left in share the error), nor by svd or paper.
  std::optional<double> held_out_rms_deg;
  bool robust = true;  ///< whether the robust steps ran
  /// Every INS attitude 0 (a fixed mount, e.g. a telescope): T_i_t is then
  /// T_n_t and its TPOINT equivalents IA, AN, AW mean something.
  bool fixed_mount = false;
  /// The noise figures given, those the fit used (estimated unless given
  /// was asked for or the redundancy was too small), and how.
  NoiseModel noise_given, noise_used;
  std::string noise_method = "given";
  std::array<double, 2> noise_factor{1.0, 1.0};      ///< variance factors: INS, LOS
  std::array<double, 2> noise_redundancy{0.0, 0.0};  ///< their redundancies
  /// The targets' position error (vehicle GNSS and target survey, ∝ 1/range)
  /// apart from the rest of the line of sight's.
  PositionNoise noise_positions;
  /// Serial correlation of the residuals in file order: the integrated
  /// autocorrelation time in sightings (1 when none was found) over
  /// `correlation_lags` lags. Above 1 the covariance accounts for it (a
  /// track's successive sightings share their errors).
  double correlation_time = 1.0;
  int correlation_lags = 0;

  /// Covariance of the small rotation δθ of T_i_t (rad², frame t).
  Eigen::Matrix3d rotation_covariance() const;
  /// 1σ of a mount term in radians (0 when not fitted).
  double term_sigma_rad(MountTerm t) const;
};

/// The sightings of a fine calibration, prepared one by one as they are
/// read: a large campaign need not be held as `Sighting`s (about 250 bytes
/// each) beside the compact form the fit works on (about 270). The options
/// given here fix how each sighting is prepared (noise figures, latency,
/// lever arm) and are the calibration's.
class FineSightings {
 public:
  explicit FineSightings(FineOptions options);
  FineSightings(FineSightings&&) noexcept;
  FineSightings& operator=(FineSightings&&) noexcept;
  ~FineSightings();
  /// Adds a sighting. Throws tcal::InputError (naming its id and line) for
  /// a sighting without encoder reading or target.
  void add(const Sighting& s);
  /// Room for `n` sightings in all.
  void reserve(std::size_t n);
  std::size_t size() const;
  const FineOptions& options() const;

 private:
  friend FineResult fine_calibrate(FineSightings&& sightings);
  struct Impl;
  /// Throws std::logic_error once moved from (fine_calibrate() takes it).
  Impl& impl() const;
  std::unique_ptr<Impl> impl_;
};

/// Fine calibration of the sightings added, with their options (the
/// overload below, without holding the sightings themselves). Takes them:
/// `sightings` is empty afterwards.
FineResult fine_calibrate(FineSightings&& sightings);

/// Fine calibration. Throws tcal::ModelError for data that determine no
/// rotation (fewer than two sightings, fewer than two distinct directions,
/// eq. 11 with other than three sightings or a singular matrix); weak data
/// (near-parallel directions, one vehicle attitude) and a noise model the
/// residuals contradict give `warnings`.
FineResult fine_calibrate(const std::vector<Sighting>& sightings, const FineOptions& options);

/// Eq. 11 itself: `[t1 t2 t3][i1 i2 i3]⁻¹` for three direction pairs (not
/// orthonormalised). Throws tcal::ModelError when [i1 i2 i3] is singular.
Eigen::Matrix3d eq11_matrix(const std::array<Eigen::Vector3d, 3>& t,
                            const std::array<Eigen::Vector3d, 3>& i);

}  // namespace tcal
