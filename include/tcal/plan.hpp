#pragma once
/// @file plan.hpp
/// Planning a calibration campaign before driving out (SPEC 5.4): the
/// covariance the fine calibration will have, predicted from the Fisher
/// information of the planned sightings, and the greedy choice of stops.
///
/// Conventions as in fine.hpp: a sighting's residual is the predicted minus
/// the measured LOS in the tangent plane at the LOS, rows (azimuth × cos E,
/// elevation); the rotation block is the small rotation δθ of T_i_t in frame
/// t (parameter_block.hpp). Degrees (and s, m) at this interface, radians
/// inside. The planned sightings are *noise-free*: the INS attitude, the
/// target (angles or positions) and the encoders as the truth gives them
/// (campaign.hpp: simulate_stops() with zero noise); the noise that the fit
/// will see is the NoiseModel, propagated exactly as the fine calibration
/// weights a sighting (INS attitude through the target direction, tracker,
/// encoders, target angles or positions).

#include <array>
#include <cstddef>
#include <limits>
#include <string>
#include <vector>

#include "tcal/calibration.hpp"
#include "tcal/mount_model.hpp"
#include "tcal/noise_model.hpp"
#include "tcal/parameter_block.hpp"
#include "tcal/sightings.hpp"

namespace tcal {

struct PlanOptions {
  /// The mount terms the fit will estimate (indexed by MountTerm).
  std::array<bool, kMountTermCount> terms{};
  /// Estimate the latency (SPEC 5.1) when the planned sightings carry INS
  /// rates, as `tcal fine` does; without rates it is never in the model.
  bool latency = true;
  /// The known lever arm the position targets are read with (frame i, m).
  Eigen::Vector3d lever_arm_i_m = Eigen::Vector3d::Zero();
  /// |correlation| above which a pair of parameters is reported as degenerate.
  double degenerate_correlation = 0.95;
};

struct PlanPrediction {
  /// The fitted parameters by name (rot_x, rot_y, rot_z of T_i_t, the
  /// terms, latency_s), their truth values, predicted σ and covariance in
  /// their units (deg, s). Empty covariance when the plan does not
  /// determine them (`determined` false).
  ParameterSet parameters;
  /// Correlations of the fitted parameters (covariance order).
  Eigen::MatrixXd correlation;
  /// Whether the Fisher information has full rank.
  bool determined = false;
  /// √(mean over the verification rows of trace Σ_k), Σ_k the 2×2
  /// covariance of the calibration-induced pointing error of row k (SPEC
  /// 5.4; the same figure as FineResult::predicted_pointing_sigma_deg but
  /// on the verification directions). Infinite when not determined.
  double predicted_pointing_sigma_deg = std::numeric_limits<double>::infinity();
  /// √trace Σ_k of each verification row, degrees.
  std::vector<double> verification_sigma_deg;
  /// Degenerate pairs, parameters the plan does not determine, terms the
  /// fine calibration would not fit on these sightings.
  std::vector<std::string> warnings;
};

/// Predicts the calibration's uncertainty for planned noise-free sightings
/// `planned` (at least one) and verification directions `verification`
/// (noise-free sightings too; at least one), at the true calibration
/// `truth` (its T_i_t, mount terms and latency; the linearisation point).
/// The covariance is the inverse Fisher information Σ_k A_kᵀ A_k, A_k the
/// whitened residual Jacobian of sighting k (fine_problem.hpp), i.e. the
/// Cramér–Rao bound of the maximum-likelihood fit with the given noise; it
/// is exact to first order in the noise (the fit is linear in the
/// parameters near the truth: the second-order terms are below 1 % for
/// noises ≤ 0.1°). Validated against Monte Carlo fits within 15 %
/// (docs/plan.md, bench/bench_plan.cpp). Throws tcal::InputError for empty
/// inputs or sightings without encoders or targets.
PlanPrediction predict_calibration(const std::vector<Sighting>& planned,
                                   const std::vector<Sighting>& verification,
                                   const Calibration& truth, const NoiseModel& noise,
                                   const PlanOptions& options);

/// The stops chosen from `candidates`, in the order to drive them, and the
/// predicted figure after each (infinite while the parameters are not yet
/// determined).
struct PlanChoice {
  std::vector<std::size_t> order;  ///< indices into the candidates
  std::vector<double> predicted_after_each_stop_deg;
};

/// Greedy V-optimal (A-optimal in the verification metric) design: stop
/// after stop, the candidate that most lowers trace(M (F + P)⁻¹), F the
/// Fisher information so far, M the mean Jᵀ J of the verification rows (so
/// the criterion is the predicted figure squared) and P a weak prior (1 rad,
/// 1 s) that only breaks ties while F is singular (the first one or two
/// stops). Each candidate is used at most once. Throws tcal::InputError when
/// `n` is 0 or exceeds the candidates.
PlanChoice choose_stops(const std::vector<Sighting>& candidates,
                        const std::vector<Sighting>& verification, const Calibration& truth,
                        const NoiseModel& noise, const PlanOptions& options, std::size_t n);

/// The physical mount terms (mount_model.hpp) whose basis stays within
/// kMaxTermBasis on every planned sighting (TF and TX both, where TX's cot E
/// stays bounded): what `tcal plan --terms physical` assumes.
std::array<bool, kMountTermCount> physical_terms_supported(const std::vector<Sighting>& planned,
                                                           const NoiseModel& noise);

}  // namespace tcal
