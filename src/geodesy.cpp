#include "tcal/geodesy.hpp"

#include <GeographicLib/Geodesic.hpp>
#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"

namespace tcal {

void validate_position(const GeodeticPosition& p, const std::string& what) {
  if (!std::isfinite(p.lat_deg) || std::abs(p.lat_deg) > 90.0)
    throw InputError(what + ": latitude must be within [-90, 90]");
  if (!std::isfinite(p.lon_deg) || std::abs(p.lon_deg) > 540.0)
    throw InputError(what + ": longitude must be within [-540, 540]");
  if (!std::isfinite(p.h_m) || p.h_m < kMinHeightM || p.h_m > kMaxHeightM)
    throw InputError(what + ": height must be within [-12000, 1e7] m");
}

double refraction_angle_rad(const GeodeticPosition& v, const GeodeticPosition& t, double k) {
  if (k == 0.0) return 0.0;
  const auto& g = GeographicLib::Geodesic::WGS84();
  double s12 = 0, azi1 = 0, azi2 = 0;
  g.Inverse(v.lat_deg, v.lon_deg, t.lat_deg, t.lon_deg, s12, azi1, azi2);
  const double a = g.EquatorialRadius(), f = g.Flattening();
  const double e2 = f * (2 - f);
  const double sphi = std::sin(deg_to_rad(v.lat_deg));
  const double w = std::sqrt(1 - e2 * sphi * sphi);
  const double M = a * (1 - e2) / (w * w * w), N = a / w;  // meridian, prime vertical
  const double ca = std::cos(deg_to_rad(azi1)), sa = std::sin(deg_to_rad(azi1));
  const double R_alpha = 1.0 / (ca * ca / M + sa * sa / N);  // Euler's formula
  return k * (s12 / R_alpha) / 2.0;
}

TargetAngles target_angles(const GeodeticPosition& vehicle, const GeodeticPosition& target,
                           double refraction_k) {
  return target_angles(vehicle, Eigen::Vector3d::Zero(), target, refraction_k);
}

TargetAngles target_angles(const GeodeticPosition& vehicle, const Eigen::Vector3d& offset_n,
                           const GeodeticPosition& target, double refraction_k) {
  validate_position(vehicle, "vehicle position");
  validate_position(target, "target position");
  if (!offset_n.allFinite()) throw InputError("the origin offset is not finite");
  const GeographicLib::LocalCartesian enu(vehicle.lat_deg, vehicle.lon_deg, vehicle.h_m);
  double x = 0, y = 0, z = 0;
  enu.Forward(target.lat_deg, target.lon_deg, target.h_m, x, y, z);
  const Eigen::Vector3d v = Eigen::Vector3d(x, y, z) - offset_n;
  const double range = v.norm();
  if (!(range > 1e-3))
    throw InputError(offset_n.isZero() ? "target and vehicle positions coincide"
                                       : "the target is at the turntable centre");
  TargetAngles out;
  const AzElDeg ae = azel_from_direction(v);
  out.az_deg = ae.az_deg;
  out.el_deg = ae.el_deg + rad_to_deg(refraction_angle_rad(vehicle, target, refraction_k));
  out.range_m = range;
  return out;
}

}  // namespace tcal
