#pragma once
// Template bodies of mount_model.hpp, kept out of it for reading.
#include <cmath>

namespace tcal {
namespace detail {
// A term that is zero and carries no derivative contributes nothing, so its
// basis is not evaluated (TX's cot E is infinite at the horizon: 0 · ∞ would
// be NaN). A Jet (value .a, derivatives .v) of a *fitted* term that happens
// to be zero does carry a derivative — the basis — and is evaluated.
template <typename T>
bool is_plain_zero(const T& c) {
  if constexpr (requires { c.a; c.v; }) {
    return c.a == 0.0 && c.v.isZero();
  } else {
    return c == 0.0;
  }
}
}  // namespace detail

template <typename T>
T mount_term_basis(const MountTermDef& d, const T& az, const T& e0) {
  using std::cos;
  using std::sin;
  const double k = d.k;
  switch (d.basis) {
    case TermBasis::sin_kA: return sin(k * az);
    case TermBasis::cos_kA: return cos(k * az);
    case TermBasis::sin_kE: return sin(k * e0);
    case TermBasis::cos_kE: return cos(k * e0);
    case TermBasis::cot_E: return cos(e0) / sin(e0);
    case TermBasis::none: break;
  }
  return T(0.0);
}

template <typename T>
void mount_los(const T* terms, const T& az, const T& el, T* v) {
  using std::cos;
  using std::sin;
  T ca = T(0.0), npae = T(0.0);
  const T e0 = el + terms[static_cast<int>(MountTerm::IE)];
  T a = az, e = e0;
  for (const MountTermDef& d : kMountTermTable) {
    const T& c = terms[static_cast<int>(d.id)];
    switch (d.role) {
      case TermRole::collimation: ca = c; break;
      case TermRole::npae: npae = c; break;
      case TermRole::az_shift:
        if (!detail::is_plain_zero(c)) a += d.sign * c * mount_term_basis(d, az, e0);
        break;
      case TermRole::el_shift:
        if (!detail::is_plain_zero(c)) e += d.sign * c * mount_term_basis(d, az, e0);
        break;
      case TermRole::el_index: break;  // in e0
    }
  }
  // c = (sin CA, cos CA, 0) rotated by Rx(e), Ry(−NPAE), Rz(−A′).
  const T se = sin(e), ce = cos(e);
  T x2 = T(0.0), y2 = ce, z2 = se;
  // Without CA and NPAE (most fits and every ideal turntable) their
  // rotations are the identity: the same numbers without four trig calls
  // (eight for a jet).
  if (!detail::is_plain_zero(ca) || !detail::is_plain_zero(npae)) {
    const T sc = sin(ca), cc = cos(ca);
    const T x1 = sc, y1 = cc * ce, z1 = cc * se;  // after Rx(e)
    const T sn = sin(npae), cn = cos(npae);
    // Active Ry(−n): x' = x cos n − z sin n, z' = x sin n + z cos n.
    x2 = x1 * cn - z1 * sn, y2 = y1, z2 = x1 * sn + z1 * cn;
  }
  const T sa = sin(a), cs = cos(a);
  // Active Rz(−A′) (clockwise by A′): x' = x cos A + y sin A, y' = −x sin A + y cos A.
  v[0] = x2 * cs + y2 * sa;
  v[1] = -x2 * sa + y2 * cs;
  v[2] = z2;
}

}  // namespace tcal
