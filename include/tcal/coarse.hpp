#pragma once
/// @file coarse.hpp
/// Indoor coarse calibration with an electronic level (paper sections 3.1,
/// 5.2, 6.1; SPEC section 2).
///
/// Conventions: a level reading is the tilt of the LOS above the horizontal,
/// positive when the end towards the target is higher (SPEC section 2; the
/// paper's "the reading is R_t" holds for a level of the opposite sign). The
/// turntable's attitude in n is `T_n_t = T(−H_t, P_t, R_t)` (eq. 1 read as
/// eq. 7). Readings and results in degrees.
///
/// Procedure: (1) azimuth encoder 0, elevation encoder E₁ near zero:
/// reading α; (2) azimuth 180°, same elevation: α′; (3) elevation to its
/// true zero (encoder E₁ − α₀), azimuth 90°: r. With the LOS elevation e in t
/// at step 1, exactly
///   sin α  =  sin P_t cos e + cos P_t cos R_t sin e,
///   sin α′ = −sin P_t cos e + cos P_t cos R_t sin e,
///   sin r  =  cos P_t sin(e₃ − R_t),   e₃ = e − α₀ (≈ 0),
/// whose small-angle forms are the paper's α₀ = (α + α′)/2,
/// P_t = (α − α′)/2 and r = −R_t.

#include <Eigen/Core>
#include <string>

#include "tcal/calibration.hpp"
#include "tcal/mount_model.hpp"
#include "tcal/solver_status.hpp"

namespace tcal {

enum class LevelUnit { deg, arcsec, digits };
/// Parses "deg", "arcsec" or "digits"; throws tcal::InputError otherwise.
LevelUnit parse_level_unit(const std::string& s);

/// A digital electronic level. Default: the paper's SDS9 on range I,
/// 1 digit = 0.01 mm/m (≈ 2.06″), display range ±2000 digits (≈ ±1.15°).
struct ElectronicLevel {
  double digit_mm_per_m = 0.01;
  double range_digits = 2000.0;
  /// One digit as an angle, degrees.
  double resolution_deg() const;
  /// Largest tilt the level shows, degrees.
  double range_deg() const;
  /// A reading in `unit` as a tilt in degrees. Throws tcal::InputError when
  /// it is not finite or outside the level's range (no clamping); `what`
  /// names the reading.
  double to_deg(double value, LevelUnit unit, const std::string& what) const;
  /// A tilt as the level would show it in digits (rounded to whole digits).
  double to_digits(double tilt_deg) const;
};

/// The three level readings of the procedure, degrees.
struct LevelReadings {
  double az0_deg = 0.0;
  double az180_deg = 0.0;
  double az90_deg = 0.0;
};

struct CoarseInput {
  LevelReadings readings;
  double ins_pitch_deg = 0.0;  ///< INS pitch read during the session
  double ins_roll_deg = 0.0;   ///< INS roll read during the session
  double encoder_el_deg = 0.0; ///< elevation encoder reading at steps 1-2
};

struct CoarseResult {
  double alpha0_deg = 0.0;      ///< LOS elevation in t at encoder E₁ (exact)
  double pitch_t_deg = 0.0;     ///< P_t (exact)
  double roll_t_deg = 0.0;      ///< R_t (exact)
  double delta_pitch_deg = 0.0; ///< ΔP = P_t − P
  double delta_roll_deg = 0.0;  ///< ΔR = R_t − R
  /// Elevation index: true LOS elevation in t = encoder reading + IE,
  /// IE = α₀ − E₁.
  double elevation_index_deg = 0.0;
  /// The paper's small-angle values, for comparison.
  double alpha0_small_deg = 0.0, pitch_t_small_deg = 0.0, roll_t_small_deg = 0.0;
  SolverStatus status;  ///< the fixed-point iteration's
};

/// What a coarse calibration leaves unknown or uncertain.
struct CoarseAccuracy {
  /// 1σ of the elevation of a horizontal LOS: a reading's quantisation is
  /// uniform over one digit (σ = q/√12); the elevation at turntable azimuth
  /// A moves by δα₀ + δP cos A − δR sin A, with δα₀, δP ~ σ/√2 and δR ~ σ,
  /// so the worst azimuth gives σ·√1.5.
  double elevation_sigma_deg = 0.0;
  double elevation_max_error_deg = 0.0;  ///< q/2 + q/2 = q
  /// The heading is not calibrated: search within the mounting tolerance
  /// plus half the field of view.
  double azimuth_search_band_deg = 0.0;
};
CoarseAccuracy coarse_accuracy(const ElectronicLevel& level, double heading_tolerance_deg,
                               double fov_deg);

/// Solves the exact relations above by fixed-point iteration from the
/// small-angle values (contraction ~ tilt², so ≤ 10 iterations reach 1e-15
/// rad over the level's whole range). Throws tcal::InputError for readings
/// no turntable attitude can produce.
CoarseResult coarse_calibrate(const CoarseInput& in);

/// Level readings (degrees, unquantised) that a turntable with attitude
/// `T_n_t` and mount `mount` gives under the procedure, the operator having
/// turned to E₁ − (α + α′)/2 for step 3. The forward model used by tests and
/// the simulator.
LevelReadings simulate_level_readings(const Eigen::Matrix3d& T_n_t, const MountModel& mount,
                                      double encoder_el_deg);

/// The coarse calibration file's model: kind coarse, ΔP, ΔR and IE set,
/// `T_i_t` = T(0, ΔP, ΔR).
Calibration coarse_calibration(const CoarseResult& r);

}  // namespace tcal
