#pragma once
/// @file check.hpp
/// In service (issue 29): is a stored calibration still right? `check`
/// tests a few new sightings against it, `compare` tests two calibrations
/// of one system against each other (docs/in-service.md).
///
/// Conventions: degrees (and s, m) at this interface, radians inside. The
/// rotation's parameters are the small rotation δθ = (rot_x, rot_y, rot_z)
/// in frame t of parameter_block.hpp, `T = exp([δθ]×) T̂`. Residuals are
/// predicted minus measured LOS in the tangent plane at the measured LOS
/// (azimuth × cos E, elevation), as in fine.hpp. A calibration's
/// uncertainty is read from its file (docs/calibration-format.md): the
/// `covariance` of its fitted parameters, the noise figures it was fitted
/// with (`noise_estimation.given`) and the variance factors it estimated
/// (`noise_estimation.variance_factors`).

#include <array>
#include <limits>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tcal/calibration.hpp"
#include "tcal/noise_model.hpp"
#include "tcal/sightings.hpp"

namespace tcal {

/// The test level of check() and compare(): 5 %.
inline constexpr double kCheckLevel = 0.05;

/// P(χ²_dof > x), the upper tail of the χ² distribution (dof ≥ 1).
double chi2_upper_tail(double x, int dof);
/// The χ²_dof quantile of upper tail `alpha` (χ² > it with probability alpha).
double chi2_quantile_upper(double alpha, int dof);
/// P(F > f) for Fisher's F with (d1, d2) degrees of freedom (d2 may be
/// +inf: then P(χ²_d1 > d1 f)).
double f_upper_tail(double f, double d1, double d2);
/// The F(d1, d2) quantile of upper tail `alpha`.
double f_quantile_upper(double alpha, double d1, double d2);

/// What a calibration file says of its own uncertainty.
struct StoredUncertainty {
  /// Names of the fitted parameters (the file's `covariance.parameters`),
  /// and their covariance in their units (deg², s², m²). Empty: the
  /// calibration carries none (it is taken as exact).
  std::vector<std::string> names;
  Eigen::MatrixXd covariance;
  /// The noise figures the fit was given and the variance factors it
  /// estimated (INS attitude, line of sight; `position_factor` 0: the
  /// positions share the line of sight's).
  NoiseModel noise_given;
  std::array<double, 2> variance_factors{1.0, 1.0};
  double position_factor = 0.0;
  /// Where the calibration's predicted pointing holds: encoder elevations
  /// (low, high) and azimuth arc (from, to, clockwise), deg; absent when the
  /// file has no `uncertainty.predicted_pointing_domain`.
  std::optional<std::array<double, 2>> domain_el_deg, domain_az_deg;
  /// How the noise was found: "noise_estimation", "noise_model" (figures
  /// taken as final) or "default" (neither in the file).
  std::string noise_source;
  /// `noise_estimation.method` ("variance components", "common factor",
  /// "given ...") and the redundancies of the factors (ins_attitude,
  /// line_of_sight; positions when apart, else 0): how well the factors are
  /// known, which the test allows for (docs/in-service.md).
  std::string noise_method = "given";
  std::array<double, 2> redundancy{0.0, 0.0};
  double position_redundancy = 0.0;
  /// Sightings the fit excluded as outliers (`fit.excluded_count`).
  int excluded = 0;
};
/// Reads the uncertainty of `cal` from its extra keys. Throws
/// tcal::InputError naming `source` (and, when `text` is the file's text,
/// the line and column of the offending key) for a malformed covariance or
/// noise block.
StoredUncertainty stored_uncertainty(const Calibration& cal, const std::string& source,
                                     const std::string& text = "");

/// One parameter of the correction check() fits about the calibration.
struct CheckParameter {
  std::string name, unit;
  /// The correction's value (the posterior mean about the stored value)
  /// and its posterior 1σ, in `unit`.
  double moved = 0.0, sigma = 0.0;
  /// `moved` over its spread under "the calibration holds" (a standard
  /// normal then); 0 when the sightings do not inform the parameter.
  double z = 0.0;
  /// The prior 1σ: the stored covariance's, or kTermToleranceDeg for a
  /// term the calibration did not fit (check_calibration's extra terms).
  double prior_sigma = 0.0;
  bool stored = true;  ///< in the calibration's covariance
  /// The step the sightings alone estimate (current value minus stored,
  /// generalised least squares without the prior, the stored value's own
  /// error a nuisance): unbiased whatever the step, with its 1σ
  /// √((F⁻¹)_jj + C_jj), F the sightings' information and C the stored
  /// covariance, and the 1σ of the sightings alone √((F⁻¹)_jj). Absent when
  /// the sightings alone do not determine every correction parameter.
  std::optional<double> step, step_sigma, step_data_sigma;
};

struct CheckOptions {
  double level = kCheckLevel;
  /// Mount terms added to the correction when the calibration did not fit
  /// them, each with the prior σ kTermToleranceDeg (0.05°) about its stored
  /// value: the elevation index by default, which a shock moves.
  std::vector<std::string> extra_terms{"IE"};
  /// Count the sightings the calibration excluded at the exclusion
  /// threshold (FineOptions::outlier_chi2, their least squared normalised
  /// residual) in its variance factors, which the exclusion otherwise
  /// biases low (docs/in-service.md): the factors and the stored
  /// covariance are scaled by (ν + m c) / (ν + 2m) and ν becomes ν + 2m.
  bool count_excluded = true;
  /// Grid over the domain for the pointing figures: elevations × azimuths.
  int grid_el = 9, grid_az = 36;
};

struct CheckResult {
  std::size_t sightings = 0;
  /// rᵀ (Σ + J C Jᵀ)⁻¹ r over all sightings at the stored calibration and
  /// its degrees of freedom (2 × sightings).
  double chi2 = 0.0;
  int dof = 0;
  /// Degrees of freedom of the noise scale: the calibration estimated its
  /// variance factors from this redundancy (Satterthwaite's effective
  /// value over the groups; +inf when the noise was given). The test is
  /// then F = (χ²/dof) against F(dof, noise_dof), exact for a common factor
  /// (the stored covariance carries the same factor); χ²_dof when +inf.
  double noise_dof = std::numeric_limits<double>::infinity();
  /// The factor the stored noise and covariance were scaled by for the
  /// calibration's excluded sightings (CheckOptions::count_excluded); 1: none.
  double excluded_scale = 1.0;
  /// The statistic tested ("chi2" or "F"), its value (χ², or χ²/dof), the
  /// upper-tail probability, and the threshold of the statistic at the
  /// level (its χ² equivalent: threshold_chi2 = threshold × dof for F).
  std::string statistic = "chi2";
  double value = 0.0;
  double p_value = 1.0, threshold = 0.0, threshold_chi2 = 0.0, level = kCheckLevel;
  bool holds = true;
  /// Each sighting's id and squared normalised residual under its own
  /// covariance (Σ_k + J_k C J_kᵀ).
  std::vector<std::string> ids;
  std::vector<double> normalized2;
  /// The correction fit, and the index of the parameter of largest |z|.
  std::vector<CheckParameter> correction;
  std::optional<std::size_t> moved_most;
  /// Over a grid of the domain (encoder angles): the stored calibration's
  /// predicted 1σ pointing error (RMS), and now: the RMS and largest
  /// pointing change the correction makes, and the RMS of change and
  /// posterior uncertainty together, deg.
  double pointing_stored_sigma_deg = 0.0;
  double pointing_shift_rms_deg = 0.0, pointing_shift_max_deg = 0.0;
  double pointing_now_rms_deg = 0.0;
  std::array<double, 2> domain_el_deg{0.0, 80.0}, domain_az_deg{0.0, 360.0};
  bool domain_from_file = false;
  std::string noise_source;
  std::vector<std::string> notes;
};

/// Tests `sightings` (encoder and target required; at least 3) against the
/// calibration `cal` with the uncertainty `u` (see docs/in-service.md).
/// Throws tcal::InputError for fewer than 3 sightings or a coarse
/// calibration.
CheckResult check_calibration(const Calibration& cal, const StoredUncertainty& u,
                              const std::vector<Sighting>& sightings,
                              const CheckOptions& options = {});

/// One parameter of compare().
struct CompareParameter {
  std::string name, unit;
  /// The values in A and B (the rotation's: `diff` and 0, each file's own
  /// rot_x … being 0 about its own T_i_t).
  double a = 0.0, b = 0.0;
  double diff = 0.0;        ///< A − B (rotation: δθ with T_A = exp([δθ]×) T_B)
  double sigma = 0.0;       ///< √(σ_A² + σ_B²)
  std::optional<double> z;  ///< diff / sigma; none when sigma is 0
};
struct CompareResult {
  std::vector<CompareParameter> parameters;
  /// dᵀ (C_A + C_B)⁺ d over the parameters with a σ and its dof (the rank).
  /// Each C with its file's excluded sightings counted (`excluded_scale`,
  /// as CheckOptions::count_excluded).
  double chi2 = 0.0;
  int dof = 0;
  std::array<double, 2> excluded_scale{1.0, 1.0};
  /// Degrees of freedom of the two noise scales together (Satterthwaite
  /// over each file's share of C_A + C_B and its redundancy; +inf when both
  /// were given). The test is F = χ²/dof against F(dof, noise_dof), or χ²
  /// when +inf (CheckResult, same fields).
  double noise_dof = std::numeric_limits<double>::infinity();
  std::string statistic = "chi2";
  double value = 0.0;
  double p_value = 1.0, threshold = 0.0, threshold_chi2 = 0.0, level = kCheckLevel;
  bool consistent = true;
  /// Largest and RMS angle between the two calibrations' LOS for the same
  /// encoder reading over the grid, and where the largest is, deg.
  double pointing_max_deg = 0.0, pointing_rms_deg = 0.0;
  double worst_az_deg = 0.0, worst_el_deg = 0.0;
  std::array<double, 2> domain_el_deg{0.0, 80.0}, domain_az_deg{0.0, 360.0};
  bool domain_from_file = false;
  std::vector<std::string> notes;
};
/// Compares two calibrations of one system (docs/in-service.md). Throws
/// tcal::InputError for a coarse calibration.
CompareResult compare_calibrations(const Calibration& a, const StoredUncertainty& ua,
                                   const Calibration& b, const StoredUncertainty& ub,
                                   int grid_el = 17, int grid_az = 72);

/// The JSON of a check (docs/in-service.md): the test, the correction, the
/// pointing figures and the verdict.
nlohmann::ordered_json to_json(const CheckResult& r);
/// The JSON of a comparison (docs/in-service.md).
nlohmann::ordered_json to_json(const CompareResult& r);

}  // namespace tcal
