#include "tcal/simulate.hpp"

#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/pointing.hpp"

namespace tcal {

Sighting simulate_sighting(const Calibration& truth, const TruePose& pose, const NoiseModel& nm,
                           std::mt19937_64& rng, const std::string& id) {
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Vector3d u_n = direction_from_azel(pose.target_n);
  Eigen::Vector3d v_t = truth.T_n_t(pose.attitude) * u_n;
  // Tracker: the LOS sits off the target by a random tangent vector.
  const AzElDeg at = azel_from_direction(v_t);
  const double A = deg_to_rad(at.az_deg), E = deg_to_rad(at.el_deg);
  const Eigen::Vector3d e_az(std::cos(A), -std::sin(A), 0);
  const Eigen::Vector3d e_el(-std::sin(E) * std::sin(A), -std::sin(E) * std::cos(A), std::cos(E));
  const double st = deg_to_rad(nm.tracking_deg);
  v_t = (v_t + st * g(rng) * e_az + st * g(rng) * e_el).normalized();
  AzElDeg enc = truth.mount.encoder_from_los(v_t);
  enc.az_deg = wrap_0_360_deg(enc.az_deg + nm.encoder_deg * g(rng));
  enc.el_deg += nm.encoder_deg * g(rng);

  Sighting s;
  s.id = id;
  s.encoder = enc;
  s.attitude = {wrap_0_360_deg(pose.attitude.heading_deg + nm.heading_deg * g(rng)),
                pose.attitude.pitch_deg + nm.pitch_deg * g(rng),
                pose.attitude.roll_deg + nm.roll_deg * g(rng)};
  // Target angle error as an arc on the sky in each axis.
  const double ce = std::max(std::cos(deg_to_rad(pose.target_n.el_deg)), 1e-9);
  s.target_n = AzElDeg{wrap_0_360_deg(pose.target_n.az_deg + nm.target_angle_deg * g(rng) / ce),
                       pose.target_n.el_deg + nm.target_angle_deg * g(rng)};
  return s;
}

std::vector<TruePose> field_poses(std::mt19937_64& rng, int count, double target_az_deg,
                                  double tilt_deg, int targets, double max_el_deg) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<TruePose> poses;
  for (int k = 0; k < count; ++k) {
    TruePose p;
    p.attitude = {wrap_0_360_deg(360.0 * k / count + 20.0 * u(rng)), tilt_deg * u(rng),
                  tilt_deg * u(rng)};
    const int t = k % std::max(targets, 1);
    p.target_n = {wrap_0_360_deg(target_az_deg + 360.0 * t / std::max(targets, 1)),
                  targets > 1 ? max_el_deg * (0.5 + 0.5 * u(rng)) * (t % 2 ? 1 : 0.3)
                              : -0.118 + 0.05 * u(rng)};
    poses.push_back(p);
  }
  return poses;
}

}  // namespace tcal
