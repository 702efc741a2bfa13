#include "tcal/mount_model.hpp"

#include <Eigen/Dense>
#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"

namespace tcal {

const char* mount_term_name(MountTerm t) {
  switch (t) {
    case MountTerm::IE: return "IE";
    case MountTerm::CA: return "CA";
    case MountTerm::NPAE: return "NPAE";
    case MountTerm::TF: return "TF";
  }
  return "?";
}

bool MountModel::is_ideal() const {
  for (double t : term_rad)
    if (t != 0.0) return false;
  return true;
}

Eigen::Vector3d MountModel::los_from_encoder(const AzElDeg& enc) const {
  Eigen::Vector3d v;
  mount_los(term_rad.data(), deg_to_rad(enc.az_deg), deg_to_rad(enc.el_deg), v.data());
  return v;
}

AzElDeg MountModel::encoder_from_los(const Eigen::Vector3d& v_t, double az_hint_deg) const {
  const AzElDeg target = azel_from_direction(v_t, az_hint_deg);
  if (is_ideal()) return target;
  // Newton on (az, el) with the error measured in the tangent plane of the
  // target direction, which stays well-conditioned as el → ±90°.
  const Eigen::Vector3d u = direction_from_azel(target);
  const Eigen::Vector3d east = direction_from_azel_rad(deg_to_rad(target.az_deg) + kPi / 2, 0.0);
  const Eigen::Vector3d north = u.cross(east);  // completes (east, north, u)
  auto tangent = [&](const AzElDeg& e) {
    const Eigen::Vector3d w = los_from_encoder(e);
    return Eigen::Vector2d(w.dot(east) / w.dot(u), w.dot(north) / w.dot(u));
  };
  AzElDeg x{target.az_deg, target.el_deg - rad_to_deg((*this)[MountTerm::IE])};
  constexpr double kTolDeg = 1e-11;
  for (int iter = 0; iter < 50; ++iter) {
    const Eigen::Vector2d r = tangent(x);
    constexpr double h = 1e-6;  // degrees; central differences, error ~h² ≈ 1e-12 rel.
    Eigen::Matrix2d J;
    J.col(0) = (tangent({x.az_deg + h, x.el_deg}) - tangent({x.az_deg - h, x.el_deg})) / (2 * h);
    J.col(1) = (tangent({x.az_deg, x.el_deg + h}) - tangent({x.az_deg, x.el_deg - h})) / (2 * h);
    const Eigen::Vector2d step = J.fullPivLu().solve(-r);
    if (!step.allFinite()) break;
    x.az_deg += step.x();
    x.el_deg += step.y();
    if (std::abs(step.x()) * std::cos(deg_to_rad(x.el_deg)) < kTolDeg &&
        std::abs(step.y()) < kTolDeg) {
      x.az_deg = wrap_0_360_deg(x.az_deg);
      return x;
    }
  }
  throw ModelError("mount model: no encoder reading reaches the requested direction");
}

}  // namespace tcal
