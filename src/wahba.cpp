#include "tcal/wahba.hpp"

#include <Eigen/Dense>

namespace tcal {

namespace {
Eigen::Matrix3d proper_polar(const Eigen::Matrix3d& B, Eigen::Vector3d* sv) {
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(B, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d& U = svd.matrixU();
  const Eigen::Matrix3d& V = svd.matrixV();
  Eigen::Vector3d d(1, 1, (U.determinant() * V.determinant()) < 0 ? -1 : 1);
  if (sv) *sv = svd.singularValues();
  return U * d.asDiagonal() * V.transpose();
}
}  // namespace

WahbaSolution wahba_svd(std::span<const Eigen::Vector3d> a, std::span<const Eigen::Vector3d> b,
                        std::span<const double> w) {
  Eigen::Matrix3d B = Eigen::Matrix3d::Zero();
  for (std::size_t k = 0; k < a.size(); ++k) B += w[k] * b[k] * a[k].transpose();
  WahbaSolution s;
  s.R = proper_polar(B, &s.singular_values);
  s.ok = s.singular_values[0] > 0 && s.singular_values[1] > 1e-12 * s.singular_values[0];
  return s;
}

Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& M) { return proper_polar(M, nullptr); }

}  // namespace tcal
