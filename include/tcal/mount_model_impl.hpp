#pragma once
// Template body of tcal::mount_los, kept out of mount_model.hpp for reading.
#include <cmath>

namespace tcal {

template <typename T>
void mount_los(const T* terms, const T& az, const T& el, T* v) {
  using std::cos;
  using std::sin;
  const T e0 = el + terms[0];
  const T e = e0 - terms[3] * cos(e0);
  // c = (sin CA, cos CA, 0) rotated by Rx(e), Ry(−NPAE), Rz(−A).
  const T sc = sin(terms[1]), cc = cos(terms[1]);
  const T se = sin(e), ce = cos(e);
  const T x1 = sc, y1 = cc * ce, z1 = cc * se;  // after Rx(e)
  const T sn = sin(terms[2]), cn = cos(terms[2]);
  // Active Ry(−n): x' = x cos n − z sin n, z' = x sin n + z cos n.
  const T x2 = x1 * cn - z1 * sn, y2 = y1, z2 = x1 * sn + z1 * cn;
  const T sa = sin(az), ca = cos(az);
  // Active Rz(−A) (clockwise by A): x' = x cos A + y sin A, y' = −x sin A + y cos A.
  v[0] = x2 * ca + y2 * sa;
  v[1] = -x2 * sa + y2 * ca;
  v[2] = z2;
}

}  // namespace tcal
