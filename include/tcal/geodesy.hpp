#pragma once
/// @file geodesy.hpp
/// Target angles from WGS84 positions (SPEC section 3), with GeographicLib.
///
/// Conventions: geodetic latitude and longitude in degrees, ellipsoidal
/// height in metres. The target's angles are taken in the local ENU frame n
/// at the vehicle (geodetic → ECEF → ENU), so Earth curvature is exact; the
/// three frame origins are one point (the paper's assumption, ≤ 21″ at 10 km).

#include <Eigen/Core>
#include <string>

#include "tcal/direction.hpp"

namespace tcal {

struct GeodeticPosition {
  double lat_deg = 0.0;
  double lon_deg = 0.0;
  double h_m = 0.0;
};

struct TargetAngles {
  double az_deg = 0.0;   ///< [0, 360), from north towards east
  double el_deg = 0.0;   ///< [−90, 90]
  double range_m = 0.0;  ///< slant range (straight line)
  AzElDeg azel() const { return {az_deg, el_deg}; }
};

/// Heights accepted anywhere (ellipsoidal, m): the deepest ocean trench is
/// about −11 km below the ellipsoid; 1e7 m is beyond any sensible target.
inline constexpr double kMinHeightM = -12e3;
inline constexpr double kMaxHeightM = 1e7;

/// Throws tcal::InputError unless lat ∈ [−90, 90], lon ∈ [−540, 540] and h is
/// within [kMinHeightM, kMaxHeightM]; `what` names the position in the message.
void validate_position(const GeodeticPosition& p, const std::string& what);

/// Azimuth, elevation and slant range of `target` seen from `vehicle`, exact
/// on the WGS84 ellipsoid (GeographicLib's LocalCartesian, round-off
/// ≈1e-9 m). With `refraction_k` ≠ 0 the elevation is raised by the
/// terrestrial refraction angle k·θ/2, θ the geocentric angle s/R_α between
/// the two points (s the geodesic distance, R_α the radius of curvature along
/// the azimuth); k ≈ 0.13 is typical by day. Coincident points throw
/// tcal::InputError.
TargetAngles target_angles(const GeodeticPosition& vehicle, const GeodeticPosition& target,
                           double refraction_k = 0.0);

/// As above, seen from the point `origin_offset_n_m` away from the vehicle
/// (ENU components in frame n at the vehicle, metres), the angles still in
/// frame n at the vehicle: the direction is `target − (vehicle + offset)` in
/// that frame (lever_arm.hpp says why). Throws when the target is within
/// 1 mm of that point.
TargetAngles target_angles(const GeodeticPosition& vehicle, const Eigen::Vector3d& origin_offset_n_m,
                           const GeodeticPosition& target, double refraction_k = 0.0);

/// The terrestrial refraction coefficients tcal accepts: [-k, k] (about
/// 0.13 by day; beyond 1 the ray bends more than the Earth).
inline constexpr double kMaxRefractionK = 1.0;

/// Terrestrial refraction angle (radians) for the two positions and `k`.
double refraction_angle_rad(const GeodeticPosition& vehicle, const GeodeticPosition& target,
                            double refraction_k);

}  // namespace tcal
