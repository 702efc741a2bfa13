#pragma once
// Template bodies of rotation.hpp.
#include <cmath>

namespace tcal {

template <typename T>
Eigen::Matrix<T, 3, 3> euler_to_matrix_t(const T& alpha, const T& beta, const T& gamma) {
  using std::cos;
  using std::sin;
  const T ca = cos(alpha), sa = sin(alpha);
  const T cb = cos(beta), sb = sin(beta);
  const T cg = cos(gamma), sg = sin(gamma);
  Eigen::Matrix<T, 3, 3> m;
  m << ca * cg - sa * sb * sg, cg * sa + ca * sb * sg, -cb * sg,  //
      -cb * sa, ca * cb, sb,                                       //
      ca * sg + cg * sa * sb, sa * sg - ca * cg * sb, cb * cg;
  return m;
}

template <typename T>
Eigen::Matrix<T, 3, 1> matrix_to_euler_t(const Eigen::Matrix<T, 3, 3>& m) {
  using std::atan2;
  using std::hypot;
  return {atan2(-m(1, 0), m(1, 1)), atan2(m(1, 2), hypot(m(1, 0), m(1, 1))),
          atan2(-m(0, 2), m(2, 2))};
}

}  // namespace tcal
