#pragma once
/// @file angle.hpp
/// Degree/radian conversion and angle wrapping.
///
/// Conventions: every angle that crosses a public interface (files, flags,
/// printed values, the `*_deg` members of tcal's structs) is in degrees;
/// the math inside works in radians. A name ending in `_deg` holds degrees,
/// `_rad` radians; no name without a suffix holds an angle.

#include <cmath>
#include <numbers>

namespace tcal {

inline constexpr double kPi = std::numbers::pi;
/// One arcsecond in degrees.
inline constexpr double kArcsecDeg = 1.0 / 3600.0;

constexpr double deg_to_rad(double deg) { return deg * (kPi / 180.0); }
constexpr double rad_to_deg(double rad) { return rad * (180.0 / kPi); }

/// Wrap to [0, 360). Exact for multiples of 360 (0, 360, -360 → +0) and
/// never returns -0 or 360 (tiny negative inputs that would round to 360
/// return +0).
double wrap_0_360_deg(double deg);
/// Wrap to (-180, 180]; 180 and -180 both give +180, ±0 gives +0.
double wrap_pm180_deg(double deg);
/// Wrap to [0, 2π) with the same guarantees as wrap_0_360_deg.
double wrap_0_2pi_rad(double rad);
/// Wrap to (-π, π].
double wrap_pm_pi_rad(double rad);

/// Signed shortest difference a - b of two azimuths, in (-180, 180].
inline double azimuth_difference_deg(double a_deg, double b_deg) {
  return wrap_pm180_deg(a_deg - b_deg);
}

}  // namespace tcal
