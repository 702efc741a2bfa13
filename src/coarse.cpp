#include "tcal/coarse.hpp"

#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/direction.hpp"
#include "tcal/error.hpp"

namespace tcal {

LevelUnit parse_level_unit(const std::string& s) {
  if (s == "deg") return LevelUnit::deg;
  if (s == "arcsec") return LevelUnit::arcsec;
  if (s == "digits") return LevelUnit::digits;
  throw InputError("--level-unit: expected deg, arcsec or digits, got '" + s + "'");
}

double ElectronicLevel::resolution_deg() const {
  return rad_to_deg(std::atan(digit_mm_per_m * 1e-3));
}

double ElectronicLevel::range_deg() const {
  return rad_to_deg(std::atan(range_digits * digit_mm_per_m * 1e-3));
}

double ElectronicLevel::to_deg(double value, LevelUnit unit, const std::string& what) const {
  if (!std::isfinite(value)) throw InputError(what + ": reading is not finite");
  double deg = 0.0;
  switch (unit) {
    case LevelUnit::deg: deg = value; break;
    case LevelUnit::arcsec: deg = value / 3600.0; break;
    case LevelUnit::digits: deg = rad_to_deg(std::atan(value * digit_mm_per_m * 1e-3)); break;
  }
  // A tiny tolerance so that a reading of exactly the range end, converted
  // between units, is not refused for rounding.
  if (std::abs(deg) > range_deg() * (1 + 1e-12))
    throw InputError(what + ": reading " + std::to_string(value) +
                     " is outside the level's range of ±" + std::to_string(range_deg()) + "°");
  return deg;
}

double ElectronicLevel::to_digits(double tilt_deg) const {
  return std::round(std::tan(deg_to_rad(tilt_deg)) / (digit_mm_per_m * 1e-3));
}

CoarseResult coarse_calibrate(const CoarseInput& in) {
  const double a = deg_to_rad(in.readings.az0_deg);
  const double a2 = deg_to_rad(in.readings.az180_deg);
  const double r = deg_to_rad(in.readings.az90_deg);
  CoarseResult out;
  out.alpha0_small_deg = rad_to_deg((a + a2) / 2);
  out.pitch_t_small_deg = rad_to_deg((a - a2) / 2);
  out.roll_t_small_deg = -rad_to_deg(r);

  const double alpha0_used = (a + a2) / 2;  // what the operator turned by for step 3
  const double s = (std::sin(a) + std::sin(a2)) / 2;  // cos P cos R sin e
  const double d = (std::sin(a) - std::sin(a2)) / 2;  // sin P cos e
  double e = alpha0_used, P = (a - a2) / 2, R = -r;
  auto checked_asin = [](double x) {
    if (std::abs(x) > 1.0) throw InputError("level readings are inconsistent (no attitude fits)");
    return std::asin(x);
  };
  out.status = {Termination::no_convergence, 0, "fixed-point iteration did not settle to 1e-15 rad in 50 steps"};
  for (int it = 1; it <= 50; ++it) {
    out.status.iterations = it;
    const double P1 = checked_asin(d / std::cos(e));
    const double e1 = checked_asin(s / (std::cos(P1) * std::cos(R)));
    const double R1 = (e1 - alpha0_used) - checked_asin(std::sin(r) / std::cos(P1));
    const double change = std::abs(P1 - P) + std::abs(e1 - e) + std::abs(R1 - R);
    P = P1;
    e = e1;
    R = R1;
    if (change < 1e-15) {
      out.status.termination = Termination::convergence;
      out.status.message = "fixed-point iteration settled to 1e-15 rad";
      break;
    }
  }
  out.alpha0_deg = rad_to_deg(e);
  out.pitch_t_deg = rad_to_deg(P);
  out.roll_t_deg = rad_to_deg(R);
  out.delta_pitch_deg = out.pitch_t_deg - in.ins_pitch_deg;
  out.delta_roll_deg = out.roll_t_deg - in.ins_roll_deg;
  out.elevation_index_deg = out.alpha0_deg - in.encoder_el_deg;
  return out;
}

LevelReadings simulate_level_readings(const Eigen::Matrix3d& T_n_t, const MountModel& mount,
                                      double encoder_el_deg) {
  auto tilt = [&](double az_deg, double el_deg) {
    const Eigen::Vector3d v_n = T_n_t.transpose() * mount.los_from_encoder({az_deg, el_deg});
    return azel_from_direction(v_n).el_deg;
  };
  LevelReadings r;
  r.az0_deg = tilt(0.0, encoder_el_deg);
  r.az180_deg = tilt(180.0, encoder_el_deg);
  r.az90_deg = tilt(90.0, encoder_el_deg - (r.az0_deg + r.az180_deg) / 2);
  return r;
}

CoarseAccuracy coarse_accuracy(const ElectronicLevel& level, double heading_tolerance_deg,
                               double fov_deg) {
  const double q = level.resolution_deg();
  return {q / std::sqrt(12.0) * std::sqrt(1.5), q, heading_tolerance_deg + fov_deg / 2};
}

Calibration coarse_calibration(const CoarseResult& r) {
  Calibration cal;
  cal.kind = CalibrationKind::coarse;
  cal.delta_pitch_deg = r.delta_pitch_deg;
  cal.delta_roll_deg = r.delta_roll_deg;
  cal.T_i_t = T_n_i_from_attitude({0.0, r.delta_pitch_deg, r.delta_roll_deg});
  cal.mount[MountTerm::IE] = deg_to_rad(r.elevation_index_deg);
  return cal;
}

}  // namespace tcal
