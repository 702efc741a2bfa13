#pragma once
// Internal to the fine calibration: a fit and the estimators' interfaces,
// each implemented in its own room: the robust fit (fine_robust.cpp), the
// noise scale (fine_noise.cpp), the terms (fine_terms.cpp), the covariance
// (fine_covariance.cpp), the checks and warnings (fine_diagnostics.cpp).
// They change the sightings only through FineProblem (fine_problem.hpp).
#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "fine_problem.hpp"

namespace tcal::fine_detail {

/// A fit with one set of fitted terms.
struct Fit {
  Params p;
  FreeSet fitted;
  std::vector<bool> inlier;
  SolverStatus status;
  double chi2 = 0;         // over the inliers
  double capped_chi2 = 0;  // Σ min(d², cut) over all: comparable across fits
  Eigen::MatrixXd cov;     // free_parameters(fitted) order, internal units
  bool cov_ok = false;
  NoiseScale scale;        // the variance factors the fit used
  std::string noise_method = "given";
  std::array<double, kNoiseGroups> noise_redundancy{0.0, 0.0};
  PositionNoise positions;  // NoiseEstimate::positions
  std::size_t consensus = 0;  // sightings the robust start found consistent
  /// Serial correlation of the residuals in file order (account_for_serial_correlation):
  /// integrated autocorrelation time in sightings (1: none found) and the
  /// lags it spans.
  double correlation_time = 1.0;
  int correlation_lags = 0;
  /// The fit's first robust round: the parameters its solve (from every
  /// sighting, with the Cauchy loss when robust) reached, the sightings the
  /// exclusion at its end kept, the solve's status and the scale it ran at.
  struct FirstRound {
    Params p;
    std::vector<bool> kept;
    SolverStatus status;
    NoiseScale scale;
  };
  std::optional<FirstRound> first_round;
  /// The priors the fit had (term_prior()).
  TermPrior prior;
  /// Physical terms the selection left out because a fitted parameter
  /// cannot be told apart from them (it absorbs them): the covariance
  /// allows for what they could be (account_for_absorbed_terms()).
  TermMask absorbed{};
  /// With absorbed terms: the parameters and covariance the predicted
  /// pointing σ is taken from (the fitted and the absorbed terms); empty:
  /// `fitted` and `cov`.
  FreeSet pointing_set;
  Eigen::MatrixXd pointing_cov;
};

/// How the noise scale was found (fine_noise.cpp).
struct NoiseEstimate {
  NoiseScale scale;
  std::string method;  // "variance components", "common factor", "given"
  std::array<double, kNoiseGroups> redundancy{0.0, 0.0};
  /// The positions apart or not, and why (factor = scale.position).
  PositionNoise positions;
};
/// Estimates the variance factors from the inliers of `f` at its parameters,
/// the covariances set at f.p and the whitening left at f.p and the estimate
/// (REML variance components: the fixed point of Förstner's step, found by
/// a safeguarded secant on the log ratio of the factors; a common factor
/// when a group's redundancy is too small to tell it from the other; the
/// given noise when the whole redundancy is).
NoiseEstimate estimate_noise(FineProblem& prob, const Fit& f);
/// Robust common factor from the median normalised residual (χ²₂'s median
/// is 2 ln 2), for the start before any sighting is excluded.
NoiseScale median_scale(const ObsList& obs, const Params& p, NoiseScale s);

/// Robust or plain fit (robust_fit.cpp). Without `warm`, starts from the
/// weighted SVD (or the consensus start when robust); with `warm`, from that
/// fit's parameters. With `reuse_first_round`, `warm` a fit of the same
/// parameters at the same scale whose first round converged, that round
/// stands for this one's: this fit's would redo it from `warm`'s end
/// instead of its start, reaching the same minimum to the solver's
/// tolerance (1e-11) under a whitening a step away (warm's was taken at its
/// start); the later rounds re-judge every sighting.
Fit run_fit(FineProblem& prob, const FineOptions& opt, const FreeSet& fitted, bool ml,
            const Fit* warm = nullptr, bool estimate_scale = true,
            bool reuse_first_round = false);

/// Leave-one-out prediction error of the fit `f` (PRESS; Allen 1974),
/// from its hat matrix: with A_k = W J_k and e_k = W r_k a sighting's
/// whitened Jacobian and residual and C = (Σ AᵀA + prior)⁻¹ over the
/// inliers, the residual of sighting k under the fit without it is
/// (I − A_k C A_kᵀ)⁻¹ e_k, exact for a linear model and to first order
/// here. `capped` holds each sighting's squared length capped at `cut` (a
/// sighting the fit excluded counts its own capped length, so fits that
/// exclude different sightings compare on every sighting, as the capped χ²
/// does), their sum() is PRESS; `angle2_rad2` sums the pointing error the
/// fit without each inlier makes at it, the unwhitened W⁻¹(I − A C Aᵀ)⁻¹e
/// on the sky. Under the current whitening: candidates compare under one
/// (fine_terms.cpp).
struct LeaveOneOut {
  std::vector<double> capped;
  double angle2_rad2 = 0;
  std::size_t inliers = 0;
  double sum() const;
  /// RMS over the inliers of the leave-one-out pointing error, rad.
  double rms_rad() const { return inliers ? std::sqrt(angle2_rad2 / inliers) : 0.0; }
};
LeaveOneOut leave_one_out(const ObsList& obs, const Fit& f, double cut);
/// Most sightings judged or reported by leave-one-out: thousands are a track
/// or many sightings of a few targets, whose errors they share, and leaving
/// one out keeps its twins in (review_physical()).
inline constexpr std::size_t kLeaveOneOutMaxSightings = 5000;

/// Whether the data can carry term `t`: its basis stays within
/// ±kMaxTermBasis at every sighting (fine_terms.cpp).
bool term_supported(const ObsList& obs, MountTerm t);

/// Forward selection of mount terms by BIC and significance (fine_terms.cpp).
/// Appends to `warnings` each physical term left out because a fitted
/// parameter cannot be told apart from it on these sightings.
Fit select_terms(FineProblem& prob, const FineOptions& opt, Fit start, std::vector<std::string>& log,
                 std::vector<std::string>& warnings, std::optional<ModelReview>& review);

/// Successive sightings of a continuous track share their errors (tracker,
/// INS and target errors are not white at 50–100 Hz), which the classical
/// covariance ignores, making it too small by the correlation time. When
/// the sightings are a track (every one time-stamped, in time order) and
/// the whitened residuals of the inliers, in that order, are significantly
/// correlated at lag 1 (> 3/√n), their autocorrelation ρ_l is estimated up
/// to its first non-positive lag L and the covariance becomes the sandwich
/// C M C with M = Σ_k A_kᵀA_k + Σ_{l≤L} ρ_l Σ_k (A_kᵀA_{k+l} + A_{k+l}ᵀA_k),
/// A_k the whitened Jacobian (a heteroscedasticity-and-autocorrelation
/// consistent covariance whose kernel is the residuals' own autocorrelation;
/// Newey & West 1987 use a Bartlett kernel instead). Data with no serial
/// correlation keep the classical covariance (fine_covariance.cpp).
void account_for_serial_correlation(const ObsList& obs, Fit& f);

/// A mount term's tolerance when nothing else is known of it, 1σ: a
/// machined turntable's axis errors are arcminutes (3′ covers the simulated
/// campaigns' 0.02–0.05° and the MMT runs' largest, IE 49″). It stands for an
/// absorbed term, one the data cannot tell from a fitted parameter.
inline constexpr double kTermToleranceDeg = 0.05;
/// Widens the covariance of `f` by what its absorbed terms (Fit::absorbed),
/// held at their seeds, could be: each a tolerance T (a prior given for the
/// term, else kTermToleranceDeg) that moves the fitted parameters by the
/// alias matrix A = −H_ff⁻¹ H_fa, so f.cov += A T Aᵀ instead of taking the
/// terms as known (issue 31). The increment is added to f.cov, so a track's
/// serial-correlation sandwich is kept. Sets f.pointing_set/pointing_cov to
/// the fitted parameters and the absorbed terms together, for the predicted
/// pointing σ: where the sightings are, a fitted parameter and the term it
/// absorbs compensate. Returns false (f unchanged) when nothing is absorbed
/// or there is no covariance.
bool account_for_absorbed_terms(const ObsList& obs, Fit& f);

/// Fills the uncertainty of `out` from the fit (fine_covariance.cpp).
void fill_uncertainty(FineResult& out, const ObsList& obs, const Fit& f);

/// Geometry checks and warnings before the fit (fine_diagnostics.cpp);
/// throws tcal::ModelError for data that determine no rotation.
void check_geometry(const ObsList& obs, const AttitudeSpan& span,
                    std::vector<std::string>& warnings);
/// Warnings after the fit: correlations, weak rotation, χ² against the noise.
void fit_warnings(FineResult& out);
/// The lowest and highest encoder elevation of the sightings, degrees: where
/// a calibration whose terms stand for one another holds (the warnings).
std::pair<double, double> elevation_span_deg(const ObsList& obs);
/// Refuses (tcal::ModelError) a fit no calibration can come from: a
/// consensus of less than half the sightings, no redundancy, or parameters
/// the sightings do not determine (fine_diagnostics.cpp).
void refuse_hopeless(const ObsList& obs, const Fit& f, bool noise_given);
/// Refuses (tcal::ModelError) fitted parameters that the sightings (the
/// inliers, or all when `inlier` is empty) with the priors `prior` (if
/// any) do not determine at `p`.
void check_identifiable(const ObsList& obs, const Params& p, const FreeSet& fitted,
                        const std::vector<bool>& inlier, const TermPrior* prior = nullptr);

/// Residual table and summary of `f` into `out`. With `release` the
/// sightings are consumed: each block is freed once its rows are out, so
/// that the filled part of the table (80 bytes a row) and the sightings
/// (270) are never resident together; it must then be the fit's last use of
/// them.
void fill_residuals(FineResult& out, FineProblem& prob, const Fit& f, bool release = false);

}  // namespace tcal::fine_detail
