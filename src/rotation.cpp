#include "tcal/rotation.hpp"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "tcal/angle.hpp"

namespace tcal {

Eigen::Matrix3d frame_rot_z(double a) {
  const double c = std::cos(a), s = std::sin(a);
  Eigen::Matrix3d m;
  m << c, s, 0, -s, c, 0, 0, 0, 1;
  return m;
}

Eigen::Matrix3d frame_rot_x(double b) {
  const double c = std::cos(b), s = std::sin(b);
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, c, s, 0, -s, c;
  return m;
}

Eigen::Matrix3d frame_rot_y(double g) {
  const double c = std::cos(g), s = std::sin(g);
  Eigen::Matrix3d m;
  m << c, 0, -s, 0, 1, 0, s, 0, c;
  return m;
}

Eigen::Matrix3d euler_to_matrix(const EulerRad& e) {
  return euler_to_matrix_t(e.alpha_rad, e.beta_rad, e.gamma_rad);
}

EulerRad matrix_to_euler(const Eigen::Matrix3d& T) {
  EulerRad e;
  const double cb = std::hypot(T(1, 0), T(1, 1));
  e.beta_rad = std::atan2(T(1, 2), cb);
  // Below this, α and γ are not separable to better than ~1e-10 rad; put the
  // whole turn into α (γ = 0) where T11 = cos(α ± γ), T12 = sin(α ± γ).
  constexpr double kSingular = 1e-12;
  if (cb < kSingular) {
    e.alpha_rad = std::atan2(T(0, 1), T(0, 0));
    e.gamma_rad = 0.0;
  } else {
    e.alpha_rad = std::atan2(-T(1, 0), T(1, 1));
    e.gamma_rad = std::atan2(-T(0, 2), T(2, 2));
  }
  return e;
}

Eigen::Matrix3d T_n_i_from_attitude(const Attitude& att) {
  return euler_to_matrix({deg_to_rad(-att.heading_deg), deg_to_rad(att.pitch_deg),
                          deg_to_rad(att.roll_deg)});
}

double orthogonality_error(const Eigen::Matrix3d& R) {
  return (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
}

bool is_rotation(const Eigen::Matrix3d& R, double tol) {
  if (!R.allFinite()) return false;
  return orthogonality_error(R) <= tol && R.determinant() > 0.0;
}

double rotation_angle_between(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  const Eigen::Matrix3d D = A * B.transpose();
  // atan2 form keeps small angles accurate (acos of the trace loses them).
  const Eigen::Vector3d axis(D(2, 1) - D(1, 2), D(0, 2) - D(2, 0), D(1, 0) - D(0, 1));
  return std::atan2(0.5 * axis.norm(), 0.5 * (D.trace() - 1.0));
}

}  // namespace tcal
