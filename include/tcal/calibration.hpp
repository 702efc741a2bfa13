#pragma once
/// @file calibration.hpp
/// What a calibration knows: the INS-to-turntable rotation `T_i_t` (paper
/// eq. 6), or for a coarse calibration the pitch/roll offsets of section 5.2,
/// plus the turntable's own mount terms.
///
/// Conventions: `T_i_t` is passive, `v_t = T_i_t v_i`; `T_n_t = T_i_t T_n_i`
/// (eq. 5). A coarse calibration replaces eq. 5 by the paper's approximate
/// `T̃_n_t = T(−H, P + ΔP, R + ΔR)` (eq. 11a, read as eq. 7), which does not
/// know the heading offset.

#include <Eigen/Core>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>

#include "tcal/mount_model.hpp"
#include "tcal/rotation.hpp"

namespace tcal {

enum class CalibrationKind { coarse, fine };
const char* to_string(CalibrationKind k);

struct Calibration {
  CalibrationKind kind = CalibrationKind::fine;
  /// Fine: the calibrated rotation. Coarse: T(0, ΔP, ΔR), the coarse model's
  /// value at zero INS attitude (informative only; the coarse model is used).
  Eigen::Matrix3d T_i_t = Eigen::Matrix3d::Identity();
  /// Coarse only: ΔP = P_t − P and ΔR = R_t − R, degrees.
  double delta_pitch_deg = 0.0;
  double delta_roll_deg = 0.0;
  MountModel mount;
  /// INS time minus turntable time of the same instant (SPEC 5.1), seconds:
  /// the attitude at turntable time t is the INS attitude at t + latency.
  /// Applied to rows that carry the INS rate columns.
  double latency_s = 0.0;
  std::optional<double> latency_sigma_s;
  /// The turntable's rotation centre relative to the point that the
  /// `vehicle_*` position columns give, in frame i, metres (SPEC 5.2).
  Eigen::Vector3d lever_arm_i_m = Eigen::Vector3d::Zero();
  std::optional<Eigen::Vector3d> lever_arm_sigma_m;
  /// Everything else a calibration file carries (uncertainties, fit summary,
  /// provenance), kept as read so that tools can pass it on.
  nlohmann::json extra = nlohmann::json::object();

  /// Geographic (n) to turntable (t) for one INS attitude: eq. 5 for a fine
  /// calibration, eq. 11a for a coarse one.
  Eigen::Matrix3d T_n_t(const Attitude& att) const;
};

}  // namespace tcal
