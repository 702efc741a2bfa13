#pragma once
/// @file direction.hpp
/// Direction vectors and azimuth/elevation (paper eq. 4).
///
/// Conventions: `u(A, E) = (cos E sin A, cos E cos A, sin E)` in any of the
/// frames n, i, t: azimuth from +Y towards +X (clockwise seen from above) in
/// [0, 360), elevation up from the XY plane in [−90, 90].

#include <Eigen/Core>

namespace tcal {

/// An azimuth/elevation pair in degrees (the interface type).
struct AzElDeg {
  double az_deg = 0.0;
  double el_deg = 0.0;
};

/// Eq. 4: unit vector of azimuth `az_rad`, elevation `el_rad`.
Eigen::Vector3d direction_from_azel_rad(double az_rad, double el_rad);
/// Eq. 4 with degrees.
Eigen::Vector3d direction_from_azel(const AzElDeg& a);

/// Azimuth and elevation of a non-zero vector (any length), degrees; az in
/// [0, 360), el in [−90, 90]. At the zenith and nadir (horizontal part below
/// 1e-15 of the length) the azimuth is undefined and `az_at_pole_deg` is
/// returned, so a pointing command stays where it was. Accurate to ≈1e-14°
/// everywhere (el from atan2, not asin). Throws tcal::ModelError for a zero
/// or non-finite vector.
AzElDeg azel_from_direction(const Eigen::Vector3d& v, double az_at_pole_deg = 0.0);

/// Angle between two non-zero vectors, degrees, accurate for tiny angles.
double angle_between_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b);

}  // namespace tcal
