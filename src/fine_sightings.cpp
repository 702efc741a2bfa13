// The prepared sightings of the fine calibration (fine_sightings.hpp): the
// measured LOS in doubles with its caches, the direction and its attitude
// covariance, preparation.
#include "fine_sightings.hpp"

#include <ceres/jet.h>

#include <fmt/format.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <cstring>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/rotation.hpp"
#include "tcal/wahba.hpp"

namespace tcal::fine_detail {

std::uint64_t Obs::fingerprint(const Terms& terms) {
  // splitmix64's finaliser over the bit patterns, chained.
  std::uint64_t h = 0x9e3779b97f4a7c15ULL;
  for (double t : terms) {
    std::uint64_t x;
    std::memcpy(&x, &t, sizeof x);
    h ^= x + 0x9e3779b97f4a7c15ULL + (h << 6) + (h >> 2);
    h = (h ^ (h >> 30)) * 0xbf58476d1ce4e5b9ULL;
    h = (h ^ (h >> 27)) * 0x94d049bb133111ebULL;
    h ^= h >> 31;
  }
  return h != 0 ? h : 1;
}

namespace {

/// What a pass needs of its terms, for the last terms seen on this thread:
/// a pass asks with the same terms for every sighting, so this costs a
/// plain comparison a sighting.
struct TermsMemo {
  bool valid;
  Terms terms;
  std::uint64_t key;
  double sin_ie, cos_ie, sin_ca, cos_ca, sin_npae, cos_npae;
  int n_shift;  // shift terms not exactly 0, their indices in table order
  std::array<std::int8_t, kMountTermCount> shift;
  bool az_shifted, el_shifted;  // some azimuth / elevation shift among them
};

bool is_shift(TermRole r) { return r == TermRole::az_shift || r == TermRole::el_shift; }

const TermsMemo& memo_of(const Terms& terms, std::uint64_t (*fingerprint)(const Terms&)) {
  // Invalid until the first call computes it; a constant initialiser keeps
  // the thread-local access a plain load.
  constinit thread_local TermsMemo m{false, {}, 0, 0, 1, 0, 1, 0, 1, 0, {}, false, false};
  // The same bits (stricter than ==, which would take −0 for +0: a
  // recomputation, no harm), compared in a few vector loads.
  if (!m.valid || std::memcmp(terms.data(), m.terms.data(), sizeof(Terms)) != 0) {
    m.valid = true;
    m.terms = terms;
    m.key = fingerprint(terms);
    const auto sin_cos = [&](MountTerm t, double& s, double& c) {
      s = std::sin(terms[static_cast<int>(t)]);
      c = std::cos(terms[static_cast<int>(t)]);
    };
    sin_cos(MountTerm::IE, m.sin_ie, m.cos_ie);
    sin_cos(MountTerm::CA, m.sin_ca, m.cos_ca);
    sin_cos(MountTerm::NPAE, m.sin_npae, m.cos_npae);
    m.n_shift = 0;
    m.az_shifted = m.el_shifted = false;
    for (const MountTermDef& d : kMountTermTable) {
      const int t = static_cast<int>(d.id);
      if (!is_shift(d.role) || terms[t] == 0.0) continue;
      m.shift[m.n_shift++] = static_cast<std::int8_t>(t);
      (d.role == TermRole::az_shift ? m.az_shifted : m.el_shifted) = true;
    }
  }
  return m;
}

/// sin kx and cos kx (k ≥ 1) from sin x and cos x by angle addition.
void multiple_angle(int k, double s, double c, double& sk, double& ck) {
  sk = s, ck = c;
  for (int j = 1; j < k; ++j) {
    const double t = sk * c + ck * s;
    ck = ck * c - sk * s;
    sk = t;
  }
}

/// A shift term's basis (mount_term_basis()) and its derivatives in the
/// encoder azimuth A and the index-corrected elevation E0.
struct Basis {
  double b = 0, db_da = 0, db_de0 = 0;
};

/// The trigonometry of one sighting under the memo's terms: E0 = E + IE,
/// the shifted angles A′ and E′ of mount_los(), and how they move with A
/// and E0 through the bases.
struct Angles {
  double az, e0, sa0, ca0, se0, ce0;  // A and E0
  double sa, ca, se, ce;              // A′ and E′
  double da_da = 1, de_da = 0, da_de0 = 0, de_de0 = 1;
};

Basis basis_of(const MountTermDef& d, const Angles& g) {
  Basis r;
  if (d.basis == TermBasis::none) return r;
  if (d.basis == TermBasis::cot_E) {
    r.b = g.ce0 / g.se0;
    r.db_de0 = -1.0 / (g.se0 * g.se0);
    return r;
  }
  const bool of_a = d.basis == TermBasis::sin_kA || d.basis == TermBasis::cos_kA;
  const bool is_sin = d.basis == TermBasis::sin_kA || d.basis == TermBasis::sin_kE;
  double sk, ck;
  if (d.k >= 1) {
    multiple_angle(d.k, of_a ? g.sa0 : g.se0, of_a ? g.ca0 : g.ce0, sk, ck);
  } else {
    const double x = d.k * (of_a ? g.az : g.e0);
    sk = std::sin(x), ck = std::cos(x);
  }
  r.b = is_sin ? sk : ck;
  (of_a ? r.db_da : r.db_de0) = is_sin ? d.k * ck : -d.k * sk;
  return r;
}

Angles angles_of(const Obs& o, const TermsMemo& m) {
  Angles g;
  g.az = o.az;
  g.e0 = o.el + m.terms[static_cast<int>(MountTerm::IE)];
  g.sa0 = o.sin_az, g.ca0 = o.cos_az;
  g.se0 = o.sin_el * m.cos_ie + o.cos_el * m.sin_ie;
  g.ce0 = o.cos_el * m.cos_ie - o.sin_el * m.sin_ie;
  g.sa = g.sa0, g.ca = g.ca0, g.se = g.se0, g.ce = g.ce0;
  if (m.n_shift == 0) return g;
  double a = g.az, e = g.e0;  // in mount_los()'s order of the shifts
  for (int j = 0; j < m.n_shift; ++j) {
    const MountTermDef& d = kMountTermTable[m.shift[j]];
    const Basis b = basis_of(d, g);
    const double sc = d.sign * m.terms[m.shift[j]];
    if (d.role == TermRole::az_shift) {
      a += sc * b.b, g.da_da += sc * b.db_da, g.da_de0 += sc * b.db_de0;
    } else {
      e += sc * b.b, g.de_da += sc * b.db_da, g.de_de0 += sc * b.db_de0;
    }
  }
  if (m.az_shifted) g.sa = std::sin(a), g.ca = std::cos(a);
  if (m.el_shifted) g.se = std::sin(e), g.ce = std::cos(e);
  return g;
}

/// (x, y, z) turned by mount_los()'s Rz(−A′).
Vec3 turn_by_azimuth(const Angles& g, double x, double y, double z) {
  return Vec3(x * g.ca + y * g.sa, -x * g.sa + y * g.ca, z);
}

/// mount_los() at `g`: (sin CA, cos CA, 0) turned by Rx(E′), Ry(−NPAE),
/// Rz(−A′); with `dA`/`dE`, its derivatives in A′ and E′.
Vec3 los_at(const Angles& g, const TermsMemo& m, Vec3* dA = nullptr, Vec3* dE = nullptr) {
  if (m.sin_ca == 0.0 && m.sin_npae == 0.0) {
    // Without CA and NPAE their rotations are the identity (mount_los()'s
    // own shortcut, the same numbers).
    if (dA) *dA = Vec3(g.ce * g.ca, -g.ce * g.sa, 0.0);
    if (dE) *dE = Vec3(-g.se * g.sa, -g.se * g.ca, g.ce);
    return Vec3(g.ce * g.sa, g.ce * g.ca, g.se);
  }
  const double sn = m.sin_npae, cn = m.cos_npae;
  const double x1 = m.sin_ca, y1 = m.cos_ca * g.ce, z1 = m.cos_ca * g.se;
  const double x2 = x1 * cn - z1 * sn, y2 = y1, z2 = x1 * sn + z1 * cn;
  if (dA) *dA = Vec3(-x2 * g.sa + y2 * g.ca, -x2 * g.ca - y2 * g.sa, 0.0);
  if (dE) {
    const double dz1 = m.cos_ca * g.ce;  // ∂x1/∂E′ = 0, ∂y1/∂E′ = −z1
    *dE = turn_by_azimuth(g, -dz1 * sn, -z1, dz1 * cn);
  }
  return turn_by_azimuth(g, x2, y2, z2);
}

}  // namespace

const Vec3& Obs::measured(const Terms& terms) const {
  const TermsMemo& m = memo_of(terms, &fingerprint);
  if (m.key == cached_key_) return cached_w_;
  cached_key_ = m.key;
  cached_w_ = los_at(angles_of(*this, m), m);
  return cached_w_;
}

Eigen::Matrix<double, 3, 2> Obs::measured_derivatives(const Terms& terms) const {
  const TermsMemo& m = memo_of(terms, &fingerprint);
  const Angles g = angles_of(*this, m);
  Vec3 dA, dE;
  los_at(g, m, &dA, &dE);
  Eigen::Matrix<double, 3, 2> dw;
  dw << dA * g.da_da + dE * g.de_da, dA * g.da_de0 + dE * g.de_de0;
  return dw;
}

int Obs::measured_columns(const Terms& terms, const TermMask& fitted, Vec3& w,
                          Eigen::Matrix<double, 3, kMountTermCount>& dW) const {
  const TermsMemo& m = memo_of(terms, &fingerprint);
  const Angles g = angles_of(*this, m);
  Vec3 dA, dE;
  w = los_at(g, m, &dA, &dE);
  int c = 0;
  for (const MountTermDef& d : kMountTermTable) {
    if (!fitted[static_cast<int>(d.id)]) continue;
    switch (d.role) {
      case TermRole::el_index: dW.col(c++) = dA * g.da_de0 + dE * g.de_de0; break;  // E0 = E + IE
      case TermRole::collimation: {
        // ∂(x1, y1, z1)/∂CA = (cos CA, −sin CA cos E′, −sin CA sin E′).
        const double dx1 = m.cos_ca, dz1 = -m.sin_ca * g.se;
        dW.col(c++) = turn_by_azimuth(g, dx1 * m.cos_npae - dz1 * m.sin_npae, -m.sin_ca * g.ce,
                                      dx1 * m.sin_npae + dz1 * m.cos_npae);
        break;
      }
      case TermRole::npae: {
        const double x1 = m.sin_ca, z1 = m.cos_ca * g.se;
        dW.col(c++) = turn_by_azimuth(g, -x1 * m.sin_npae - z1 * m.cos_npae, 0.0,
                                      x1 * m.cos_npae - z1 * m.sin_npae);
        break;
      }
      case TermRole::az_shift: dW.col(c++) = dA * (d.sign * basis_of(d, g).b); break;
      case TermRole::el_shift: dW.col(c++) = dE * (d.sign * basis_of(d, g).b); break;
    }
  }
  return c;
}

namespace {

/// u_i = T(−H, P, R) u_n (eq. 7) and its derivatives in H, P, R (rad).
Eigen::Matrix<double, 3, 3> attitude_sensitivity(const Attitude& a, const Vec3& u_n) {
  using Jet = ceres::Jet<double, 3>;
  const Jet H(deg_to_rad(a.heading_deg), 0), P(deg_to_rad(a.pitch_deg), 1),
      R(deg_to_rad(a.roll_deg), 2);
  const Eigen::Matrix<Jet, 3, 3> T = euler_to_matrix_t(Jet(-H), P, R);
  Eigen::Matrix<double, 3, 3> G;
  for (int r = 0; r < 3; ++r) {
    const Jet v = T(r, 0) * u_n[0] + T(r, 1) * u_n[1] + T(r, 2) * u_n[2];
    for (int c = 0; c < 3; ++c) G(r, c) = v.v[c];
  }
  return G;
}

}  // namespace

namespace {

/// u_i and its attitude covariance S_att at the attitude `att` (deg, at the
/// turntable's instant), for the target `v_n` read with the lever arm `L0`
/// and the lever arm `L` now.
void set_direction(Obs& o, const Attitude& att, const Vec3& v_n, const Vec3& L0, const Vec3& L,
                   const Vec3& sigma_att_rad) {
  const Mat3 T_n_i = T_n_i_from_attitude(att);
  Vec3 u_n = v_n;
  if (o.near) u_n = (v_n + T_n_i.transpose() * (L0 - L)).normalized();
  o.u_i = T_n_i * u_n;
  const Mat3 G = attitude_sensitivity(att, u_n);
  const Mat3 S = G * sigma_att_rad.cwiseAbs2().asDiagonal() * G.transpose();
  o.S_att = {S(0, 0), S(1, 0), S(2, 0), S(1, 1), S(2, 1), S(2, 2)};
}

Attitude attitude_of(const DirectionSource& d, double tau) {
  return {d.att_deg[0] + d.rate_deg_s[0] * tau, d.att_deg[1] + d.rate_deg_s[1] * tau,
          d.att_deg[2] + d.rate_deg_s[2] * tau};
}

}  // namespace

void AttitudeSpan::add(const Attitude& a) {
  all_zero = all_zero && a.heading_deg == 0.0 && a.pitch_deg == 0.0 && a.roll_deg == 0.0;
  if (!any) {
    any = true;
    first = a;
    return;
  }
  spread_deg = std::max({spread_deg, std::abs(azimuth_difference_deg(a.heading_deg, first.heading_deg)),
                         std::abs(a.pitch_deg - first.pitch_deg), std::abs(a.roll_deg - first.roll_deg)});
}

Movable movable(const FineOptions& opt) {
  const bool ml = opt.method == FineMethod::ml;
  return {ml && !opt.latency_s, ml && opt.estimate_lever_arm};
}

void check_preparable(const Sighting& s) {
  if (!s.encoder || !s.target_n)
    throw InputError("sighting " + s.id + " (line " + std::to_string(s.line) +
                     ") lacks an encoder reading or a target");
}

Obs prepare_one(const Sighting& s, const NoiseModel& nm, double latency_s,
                const Vec3& lever_arm_i_m, Movable moves) {
  check_preparable(s);
  Obs o;
  o.line = s.line;
  o.has_time = s.time_utc_ns.has_value();
  o.time_utc_ns = s.time_utc_ns.value_or(0);
  o.has_rates = s.ins_rate_deg_s.has_value();
  const Vec3 u_n = direction_from_azel_rad(deg_to_rad(s.target_n->az_deg),
                                           deg_to_rad(s.target_n->el_deg));
  // The range makes the lever arm matter; a star's or a body's has none.
  o.near = s.range_m.has_value();
  const Vec3 v_n = o.near ? Vec3(*s.range_m * u_n) : u_n;
  const Vec3 sigma_att(deg_to_rad(nm.heading_deg), deg_to_rad(nm.pitch_deg),
                       deg_to_rad(nm.roll_deg));
  set_direction(o, attitude_at(s, latency_s), v_n, lever_arm_i_m, lever_arm_i_m, sigma_att);
  if ((o.has_rates && moves.latency) || (o.near && moves.lever_arm)) {
    auto d = std::make_unique<DirectionSource>();
    d->att_deg = {s.attitude.heading_deg, s.attitude.pitch_deg, s.attitude.roll_deg};
    if (s.ins_rate_deg_s) d->rate_deg_s = *s.ins_rate_deg_s;
    d->v_n = v_n;
    d->lever0_i = lever_arm_i_m;
    d->sigma_att_rad = sigma_att;
    o.src = std::move(d);
  }
  o.az = deg_to_rad(s.encoder->az_deg);
  o.el = deg_to_rad(s.encoder->el_deg);
  o.sin_az = std::sin(o.az), o.cos_az = std::cos(o.az);
  o.sin_el = std::sin(o.el), o.cos_el = std::cos(o.el);
  o.sigma_target = s.range_m ? std::sqrt(2.0) * nm.position_m / *s.range_m
                             : deg_to_rad(nm.target_angle_deg);
  return o;
}

void append_prepared(ObsList& obs, const std::vector<Sighting>& sightings, const NoiseModel& nm,
                     double latency_s, const Vec3& lever_arm_i_m, Movable moves) {
  for (const auto& s : sightings)
    obs.push_back(prepare_one(s, nm, latency_s, lever_arm_i_m, moves), s.id);
}

ObsList prepare(const std::vector<Sighting>& sightings, const NoiseModel& nm, double latency_s,
                const Vec3& lever_arm_i_m, Movable moves) {
  ObsList obs;
  obs.reserve(sightings.size());
  append_prepared(obs, sightings, nm, latency_s, lever_arm_i_m, moves);
  return obs;
}

void move_direction(Obs& o, double latency_s, const Vec3& lever_i_m) {
  set_direction(o, attitude_of(*o.src, latency_s), o.src->v_n, o.src->lever0_i, lever_i_m,
                o.src->sigma_att_rad);
}

bool has_rates(const ObsList& obs) {
  return std::any_of(obs.begin(), obs.end(), [](const Obs& o) { return o.has_rates; });
}

}  // namespace tcal::fine_detail
