#include "tcal/direction.hpp"

#include <Eigen/Geometry>
#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"

namespace tcal {

Eigen::Vector3d direction_from_azel_rad(double az, double el) {
  const double ce = std::cos(el);
  return {ce * std::sin(az), ce * std::cos(az), std::sin(el)};
}

Eigen::Vector3d direction_from_azel(const AzElDeg& a) {
  return direction_from_azel_rad(deg_to_rad(a.az_deg), deg_to_rad(a.el_deg));
}

AzElDeg azel_from_direction(const Eigen::Vector3d& v, double az_at_pole_deg) {
  const double n = v.norm();
  if (!(n > 0.0) || !std::isfinite(n)) throw ModelError("direction vector is zero or not finite");
  const double horiz = std::hypot(v.x(), v.y());
  AzElDeg out;
  out.el_deg = rad_to_deg(std::atan2(v.z(), horiz));
  out.az_deg = horiz <= 1e-15 * n ? wrap_0_360_deg(az_at_pole_deg)
                                   : wrap_0_360_deg(rad_to_deg(std::atan2(v.x(), v.y())));
  return out;
}

double angle_between_deg(const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
  return rad_to_deg(std::atan2(a.cross(b).norm(), a.dot(b)));
}

}  // namespace tcal
