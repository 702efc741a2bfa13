// The fine calibration's problem: prepared sightings, parameter blocks,
// residuals, whitening and one solve (fine_problem.hpp).
#include "fine_problem.hpp"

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

Params start_params(const FineOptions& opt) {
  Params p;
  p.terms = opt.mount_seed.term_rad;
  p.latency_s = opt.latency_s.value_or(0.0);
  for (int c = 0; c < 3; ++c) p.lever_i_m[c] = opt.lever_arm_i_m[c];
  return p;
}

void Params::set_R(const Mat3& R) {
  Eigen::Quaterniond Q(R);
  Q.normalize();
  q = {Q.x(), Q.y(), Q.z(), Q.w()};
}

namespace {
constexpr const char* kLeverNames[3] = {"lever_x_m", "lever_y_m", "lever_z_m"};
}

std::vector<FreeParameter> free_parameters(const FreeSet& fitted) {
  const double rot = rad_to_deg(kTangentToRotation);
  std::vector<FreeParameter> f = {
      {"T_i_t", "rot_x", "deg", rot}, {"T_i_t", "rot_y", "deg", rot}, {"T_i_t", "rot_z", "deg", rot}};
  for (const auto& d : kMountTermTable)
    if (fitted.terms[static_cast<int>(d.id)]) f.push_back({"mount", d.name, "deg", rad_to_deg(1.0)});
  if (fitted.latency) f.push_back({"time", "latency_s", "s", 1.0});
  if (fitted.lever_arm)
    for (const char* n : kLeverNames) f.push_back({"lever_arm", n, "m", 1.0});
  return f;
}

ParameterSet parameter_set(const Params& p, const FreeSet& fitted, const Eigen::MatrixXd& cov,
                           bool with_time, bool with_lever) {
  ParameterSet set;
  const std::vector<FreeParameter> free = free_parameters(fitted);
  const int n = static_cast<int>(free.size());
  set.covariance = Eigen::MatrixXd::Zero(n, n);
  for (int a = 0; a < n && cov.rows() == n; ++a)
    for (int b = 0; b < n; ++b) set.covariance(a, b) = cov(a, b) * free[a].to_unit * free[b].to_unit;
  auto sigma = [&](int k) { return std::sqrt(std::max(set.covariance(k, k), 0.0)); };
  for (int k = 0; k < 3; ++k) set.parameters.push_back({"T_i_t", free[k].name, "deg", 0.0, sigma(k), true});
  int k = 3;
  for (const auto& d : kMountTermTable) {
    const bool f = fitted.terms[static_cast<int>(d.id)];
    const double value = rad_to_deg(p.terms[static_cast<int>(d.id)]);
    set.parameters.push_back({"mount", d.name, "deg", value, f ? sigma(k) : 0.0, f});
    k += f;
  }
  if (with_time || fitted.latency) {
    set.parameters.push_back(
        {"time", "latency_s", "s", p.latency_s, fitted.latency ? sigma(k) : 0.0, fitted.latency});
    k += fitted.latency;
  }
  if (with_lever || fitted.lever_arm)
    for (int c = 0; c < 3; ++c)
      set.parameters.push_back({"lever_arm", kLeverNames[c], "m", p.lever_i_m[c],
                                fitted.lever_arm ? sigma(k + c) : 0.0, fitted.lever_arm});
  return set;
}

Eigen::Vector2d residual_of(const Obs& o, const Mat3& R, const Terms& terms) {
  return o.E() * (R * o.u_i - o.measured(terms));
}

double normalized2(const Obs& o, const Mat3& R, const Terms& terms) {
  return (o.W() * residual_of(o, R, terms)).squaredNorm();
}

std::vector<double> normalized2_all(const ObsList& obs, const Mat3& R, const Terms& terms) {
  std::vector<double> d2(obs.size());
  for_each_chunk(obs.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) d2[k] = normalized2(obs[k], R, terms);
  });
  return d2;
}

namespace {

/// Σ of the residual under the noise model, by group: each error source
/// moves the predicted LOS by R·∂u_i (INS attitude, target) or the measured
/// one by ∂w (encoders), projected on the tangent basis; the tracker adds σ²·I.
/// Entry kNoiseGroups is the position share of the LOS group (Obs::Qp).
std::array<Eigen::Matrix2d, kNoiseGroups + 1> group_covariances(const Obs& o, const Mat3& R,
                                                                const Terms& terms,
                                                                const NoiseModel& nm) {
  std::array<Eigen::Matrix2d, kNoiseGroups + 1> Q;
  const Eigen::Matrix<double, 2, 3> E = o.E();
  const Eigen::Matrix<double, 2, 3> ER = E * R;
  Mat3 S;
  S << o.S_att[0], o.S_att[1], o.S_att[2], o.S_att[1], o.S_att[3], o.S_att[4], o.S_att[2],
      o.S_att[4], o.S_att[5];
  Q[kInsGroup] = ER * S * ER.transpose();
  // The target east and up on the sky: ER (I − u uᵀ) ERᵀ = I − p pᵀ (E's
  // rows orthonormal), p = E R u_i.
  const Eigen::Vector2d pr = ER * o.u_i;
  const double st2 = o.sigma_target * o.sigma_target;
  Q[kLosGroup] = (Eigen::Matrix2d::Identity() - pr * pr.transpose()) * st2;
  Q[kNoiseGroups] = o.near ? Q[kLosGroup] : Eigen::Matrix2d::Zero();
  Q[kLosGroup] += Eigen::Matrix2d::Identity() * std::pow(deg_to_rad(nm.tracking_deg), 2);
  const Eigen::Matrix2d Jw = E * o.measured_derivatives(terms);
  Q[kLosGroup] += Jw * Jw.transpose() * std::pow(deg_to_rad(nm.encoder_deg), 2);
  // Exactly symmetric: the storage keeps one triangle.
  for (auto& q : Q) q(0, 1) = q(1, 0) = 0.5 * (q(0, 1) + q(1, 0));
  return Q;
}

void whiten_one(Obs& o, const NoiseScale& scale) {
  Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
  for (int g = 0; g < kNoiseGroups; ++g) S += scale.theta[g] * o.Q(g);
  if (scale.position > 0) S += (scale.position - scale.theta[kLosGroup]) * o.Qp();
  // Cholesky S = L Lᵀ and W = L⁻¹ written out for 2 × 2 (Eigen's general
  // routines cost more than the arithmetic, once a sighting a pass).
  const double l00 = std::sqrt(S(0, 0));
  const double l10 = S(1, 0) / l00;
  const double l11 = std::sqrt(S(1, 1) - l10 * l10);
  if (!(S(0, 0) > 0) || !(l11 > 0) || !(S.determinant() > 0))
    throw ModelError("the noise model gives a zero variance; make some noise figure positive");
  const double w00 = 1.0 / l00;
  Eigen::Matrix2d W;
  W << w00, 0.0, -l10 * w00 / l11, 1.0 / l11;
  o.set_W(W);
}

}  // namespace

namespace {

void set_covariances_of(Obs& o, const Mat3& R, const Terms& terms, const NoiseModel& nm) {
  const auto Q = group_covariances(o, R, terms, nm);
  for (int g = 0; g < kNoiseGroups; ++g) o.set_Q(g, Q[g]);
  o.set_Qp(Q[kNoiseGroups]);
}

}  // namespace

// The passes below run on the two threads of for_each_chunk (each
// sighting on its own): at 10⁶ sightings every pass over them counts.

void FineProblem::set_directions(const Params& p) {
  const DirectionKey key{p.latency_s, p.lever_i_m};
  if (directions_ == key) return;
  const Vec3 L(p.lever_i_m[0], p.lever_i_m[1], p.lever_i_m[2]);
  for (auto& o : obs_)
    if (o.src)
      set_direction(o, attitude_of(*o.src, p.latency_s), o.src->v_n, o.src->lever0_i, L,
                    o.src->sigma_att_rad);
  directions_ = key;
}

void FineProblem::whiten(const Params& p, const NoiseScale& scale) {
  const CovarianceKey key = covariance_key(p);
  if (covariances_ == key) return rescale(scale);
  const Mat3 R = p.R();
  for_each_chunk(obs_.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) {
      set_covariances_of(obs_[k], R, p.terms, nm_);
      whiten_one(obs_[k], scale);
    }
  });
  covariances_ = key;
  whitening_ = WhiteningKey{key, scale};
}

void FineProblem::set_covariances(const Params& p) {
  const CovarianceKey key = covariance_key(p);
  if (covariances_ == key) return;
  const Mat3 R = p.R();
  for_each_chunk(obs_.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) set_covariances_of(obs_[k], R, p.terms, nm_);
  });
  covariances_ = key;
}

void FineProblem::rescale(const NoiseScale& scale) {
  // Without covariances there is nothing to whiten: whiten_one() refuses
  // the zero variance, as it should.
  if (covariances_ && whitening_ == WhiteningKey{*covariances_, scale}) return;
  for_each_chunk(obs_.size(), [&](std::size_t b, std::size_t e) {
    for (std::size_t k = b; k < e; ++k) whiten_one(obs_[k], scale);
  });
  if (covariances_) whitening_ = WhiteningKey{*covariances_, scale};
}

namespace {

/// The rotation's columns: R′ = exp(2[δ]×) R on the left (Ceres'
/// EigenQuaternionManifold, kTangentToRotation), so ∂(R′u)/∂δ = −2[Ru]×.
void rotation_columns(const Obs& o, const Vec3& v, JacobianRows& J) {
  // Row i of E [v]× is (e_i × v)ᵀ.
  const Eigen::Matrix<double, 2, 3> E = o.E();
  for (int i = 0; i < 2; ++i)
    J.block<1, 3>(i, 0) = -kTangentToRotation * Vec3(E.row(i).transpose()).cross(v).transpose();
}

/// residual_and_jacobian() with jets of M ≥ fitted.extra() derivatives
/// for the packed block (FreeSet order).
template <int M>
void packed_residual(const Obs& o, const Params& p, const Mat3& R, const FreeSet& fitted,
                     Eigen::Vector2d& r, JacobianRows& J) {
  using Jet = ceres::Jet<double, M>;
  const int m = fitted.extra();
  // The variable `k` of the jets (the caller picks M ≥ m > k).
  auto var = [](double a, int k) {
    Jet j(a);
    if (k >= 0 && k < M) j.v[k] = 1.0;
    return j;
  };
  int k = 0;
  std::array<Jet, kMountTermCount> terms;
  bool any_term = false;
  for (int j = 0; j < kMountTermCount; ++j) {
    if (fitted.terms[j]) {
      terms[j] = var(p.terms[j], k++);
      any_term = true;
    } else {
      terms[j] = Jet(p.terms[j]);
    }
  }
  Eigen::Matrix<Jet, 3, 1> u;
  if (fitted.moves_direction()) {
    const Jet tau = fitted.latency ? var(p.latency_s, k++) : Jet(p.latency_s);
    Jet lever[3];
    for (int c = 0; c < 3; ++c)
      lever[c] = fitted.lever_arm ? var(p.lever_i_m[c], k + c) : Jet(p.lever_i_m[c]);
    if (o.src) {
      u = direction_i(*o.src, o.near, tau, lever);
    } else {
      // Without a source the direction cannot move (movable()); a fit that
      // moves it anyway would see it fixed and call the block undetermined.
      if ((fitted.latency && o.has_rates) || (fitted.lever_arm && o.near))
        throw std::logic_error("fine: the sighting of line " + std::to_string(o.line) +
                               " was prepared without the direction source this fit moves");
      u = o.u_i.cast<Jet>();
    }
  } else {
    u = o.u_i.cast<Jet>();
  }
  Jet v[3];
  for (int i = 0; i < 3; ++i) v[i] = R(i, 0) * u[0] + R(i, 1) * u[1] + R(i, 2) * u[2];
  Jet w[3];
  if (any_term) {
    mount_los(terms.data(), Jet(o.az), Jet(o.el), w);
  } else {
    const Vec3& wm = o.measured(p.terms);
    for (int c = 0; c < 3; ++c) w[c] = Jet(wm[c]);
  }
  J.resize(2, 3 + m);
  const Eigen::Matrix<double, 2, 3> E = o.E();
  for (int row = 0; row < 2; ++row) {
    const Jet x = E(row, 0) * (v[0] - w[0]) + E(row, 1) * (v[1] - w[1]) +
                  E(row, 2) * (v[2] - w[2]);
    r[row] = x.a;
    for (int c = 0; c < m && c < M; ++c) J(row, 3 + c) = x.v[c];
  }
  rotation_columns(o, Vec3(v[0].a, v[1].a, v[2].a), J);
}

}  // namespace

void residual_and_jacobian(const Obs& o, const Params& p, const Mat3& R, const FreeSet& fitted,
                           Eigen::Vector2d& r, JacobianRows& J) {
  const int m = fitted.extra();
  if (m == 0) {
    // The rotation alone: closed form, no jets.
    const Vec3 v = R * o.u_i;
    r = o.E() * (v - o.measured(p.terms));
    J.resize(2, 3);
    return rotation_columns(o, v, J);
  }
  if (!fitted.moves_direction()) {
    // Rotation and terms: the term columns in doubles (Obs::measured_columns).
    const Vec3 v = R * o.u_i;
    Vec3 w;
    Eigen::Matrix<double, 3, kMountTermCount> dW;
    const int mt = o.measured_columns(p.terms, fitted.terms, w, dW);
    const Eigen::Matrix<double, 2, 3> E = o.E();
    r = E * (v - w);
    J.resize(2, 3 + mt);
    rotation_columns(o, v, J);
    J.rightCols(mt) = -E * dW.leftCols(mt);
    return;
  }
  if (m <= 1) return packed_residual<1>(o, p, R, fitted, r, J);
  if (m <= 2) return packed_residual<2>(o, p, R, fitted, r, J);
  if (m <= 4) return packed_residual<4>(o, p, R, fitted, r, J);
  if (m <= 8) return packed_residual<8>(o, p, R, fitted, r, J);
  if (m <= 12) return packed_residual<12>(o, p, R, fitted, r, J);
  if (m <= 16) return packed_residual<16>(o, p, R, fitted, r, J);
  return packed_residual<kMaxFree - 3>(o, p, R, fitted, r, J);
}

namespace {

constexpr double kCauchyB = 9.0;  // Ceres' CauchyLoss(3): ρ(s) = b ln(1 + s/b), b = 3²

}  // namespace

Params plus(const Params& p, const Eigen::VectorXd& delta, const FreeSet& fitted) {
  Params out = p;
  const Vec3 dq = delta.head<3>();
  const double nd = dq.norm();
  if (nd > 0) {
    const Vec3 s = std::sin(nd) / nd * dq;
    const Eigen::Quaterniond dqq(std::cos(nd), s.x(), s.y(), s.z());
    Eigen::Quaterniond q = dqq * Eigen::Quaterniond(p.q[3], p.q[0], p.q[1], p.q[2]);
    q.normalize();
    out.q = {q.x(), q.y(), q.z(), q.w()};
  }
  int k = 3;
  for (int j = 0; j < kMountTermCount; ++j)
    if (fitted.terms[j]) out.terms[j] += delta[k++];
  if (fitted.latency) out.latency_s += delta[k++];
  if (fitted.lever_arm)
    for (int c = 0; c < 3; ++c) out.lever_i_m[c] += delta[k++];
  return out;
}

Eigen::MatrixXd residual_jacobian(const Obs& o, const Params& p, const FreeSet& fitted) {
  Eigen::Vector2d r;
  JacobianRows J;
  residual_and_jacobian(o, p, p.R(), fitted, r, J);
  return J;
}

NormalEquations normal_equations(const ObsList& obs, const std::vector<bool>& mask,
                                 const Params& p, const FreeSet& fitted, bool robust_loss) {
  const int n = fitted.count();
  NormalEquations zero{Eigen::MatrixXd::Zero(n, n), Eigen::VectorXd::Zero(n), 0.0};
  const Mat3 R = p.R();
  NormalEquations ne = reduce_chunks(obs.size(), zero, [&](std::size_t b, std::size_t e,
                                                           NormalEquations& acc) {
    Eigen::Vector2d r;
    JacobianRows J;
    for (std::size_t k = b; k < e; ++k) {
      if (!mask[k]) continue;
      const Obs& o = obs[k];
      residual_and_jacobian(o, p, R, fitted, r, J);
      const Eigen::Vector2d w = o.W() * r;
      const double s = w.squaredNorm();
      double rho1 = 1.0;
      if (robust_loss) {
        // Ceres' corrector for a loss with ρ″ < 0 scales by √ρ′ (α = 0):
        // the step is iteratively reweighted least squares.
        rho1 = 1.0 / (1.0 + s / kCauchyB);
        acc.cost += 0.5 * kCauchyB * std::log1p(s / kCauchyB);
      } else {
        acc.cost += 0.5 * s;
      }
      // (WJ)ᵀ(WJ) = Jᵀ (WᵀW) J.
      const Eigen::Matrix2d X = rho1 * (o.W().transpose() * o.W());
      add_sandwich(acc.H.data(), n, J.data(), X(0, 0), X(0, 1), X(1, 1));
      const Eigen::Vector2d Xr = X * r;
      for (int c = 0; c < n; ++c) acc.g[c] += J(0, c) * Xr[0] + J(1, c) * Xr[1];
    }
  });
  symmetrize_lower(ne.H);
  return ne;
}

Eigen::MatrixXd covariance_from_information(const Eigen::MatrixXd& H) {
  const int n = static_cast<int>(H.rows());
  if (n == 0 || !H.allFinite()) return {};
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(H);
  const Eigen::VectorXd& lambda = es.eigenvalues();  // ascending
  const double top = lambda[n - 1];
  if (!(top > 0)) return {};
  constexpr double kMinRatio = 1e-14;  // Ceres' min_reciprocal_condition_number
  if (lambda[0] >= kMinRatio * top) {
    // Full rank: the inverse, scaled to unit diagonal first for accuracy.
    const Eigen::VectorXd d = H.diagonal().cwiseMax(1e-300).cwiseSqrt().cwiseInverse();
    const Eigen::MatrixXd Hs = d.asDiagonal() * H * d.asDiagonal();
    const Eigen::LLT<Eigen::MatrixXd> llt(Hs);
    if (llt.info() == Eigen::Success) {
      Eigen::MatrixXd C = d.asDiagonal() * llt.solve(Eigen::MatrixXd::Identity(n, n)) *
                          d.asDiagonal();
      C = 0.5 * (C + C.transpose());
      if (C.allFinite()) return C;
    }
  }
  Eigen::VectorXd inv = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i)
    if (lambda[i] >= kMinRatio * top) inv[i] = 1.0 / lambda[i];
  Eigen::MatrixXd C = es.eigenvectors() * inv.asDiagonal() * es.eigenvectors().transpose();
  C = 0.5 * (C + C.transpose());
  return C.allFinite() ? C : Eigen::MatrixXd();
}

TermPrior term_prior(const FineOptions& opt) {
  TermPrior pr;
  pr.mean = opt.mount_seed.term_rad;
  for (int t = 0; t < kMountTermCount; ++t) {
    const double s = opt.term_prior_deg[t];
    pr.sigma[t] = std::isfinite(s) && s > 0 ? deg_to_rad(s) : 0.0;
  }
  return pr;
}

void add_prior(NormalEquations& ne, const Params& p, const FreeSet& fitted, const TermPrior& prior) {
  int pos = 3;  // the packed block follows the rotation's tangent
  for (int t = 0; t < kMountTermCount; ++t) {
    if (!fitted.terms[t]) continue;
    if (prior.sigma[t] > 0 && ne.H.rows() > pos) {
      const double info = 1.0 / (prior.sigma[t] * prior.sigma[t]);
      const double d = p.terms[t] - prior.mean[t];
      ne.H(pos, pos) += info;
      ne.g[pos] += info * d;
      ne.cost += 0.5 * info * d * d;
    }
    ++pos;
  }
}

namespace {

/// The fit of solve() as minimize() sees it: the point is `p`, moved by
/// plus(); each evaluation one pass over the masked sightings.
class MaskedFit final : public NormalEquationProblem {
 public:
  MaskedFit(const ObsList& obs, const std::vector<bool>& mask, const FreeSet& fitted,
            bool robust_loss, const TermPrior* prior, Params& p)
      : obs_(obs), mask_(mask), fitted_(fitted), robust_(robust_loss), prior_(prior), p_(p) {}
  NormalEquations at(const Params& x) const {
    NormalEquations e = normal_equations(obs_, mask_, x, fitted_, robust_);
    if (prior_) add_prior(e, x, fitted_, *prior_);
    return e;
  }
  NormalEquations evaluate(const Eigen::VectorXd& delta) override {
    trial_ = plus(p_, delta, fitted_);
    trial_delta_ = delta;
    return at(*trial_);
  }
  void step(const Eigen::VectorXd& delta) override {
    if (trial_ && delta.size() == trial_delta_.size() && delta == trial_delta_)
      p_ = *trial_;
    else
      p_ = plus(p_, delta, fitted_);
    trial_.reset();
  }

 private:
  const ObsList& obs_;
  const std::vector<bool>& mask_;
  const FreeSet& fitted_;
  bool robust_;
  const TermPrior* prior_;
  Params& p_;
  std::optional<Params> trial_;
  Eigen::VectorXd trial_delta_;
};

}  // namespace

SolverStatus solve(FineProblem& prob, const std::vector<bool>& mask, const FreeSet& fitted,
                   bool robust_loss, Params& p, Eigen::MatrixXd* cov, bool optimize,
                   const TermPrior* prior) {
  MaskedFit problem(prob.sightings(), mask, fitted, robust_loss, prior, p);
  NormalEquations ne = problem.at(p);
  SolverStatus status{Termination::convergence, 0, "covariance only"};
  if (optimize) {
    status = minimize(problem, ne);
    if (fitted.moves_direction()) prob.set_directions(p);
  }
  if (cov) *cov = covariance_from_information(ne.H);
  return status;
}

Mat3 weighted_svd_rotation(const ObsList& obs, const std::vector<std::size_t>& idx,
                           const Terms& terms, bool* ok) {
  std::vector<Vec3> a, b;
  std::vector<double> w;
  for (std::size_t k : idx) {
    a.push_back(obs[k].u_i);
    b.push_back(obs[k].measured(terms));
    // Weight ∝ 1/σ² of the sighting: trace of the whitening gives Σ⁻¹'s trace.
    w.push_back((obs[k].W().transpose() * obs[k].W()).trace() / 2);
  }
  const WahbaSolution s = wahba_svd(a, b, w);
  if (ok) *ok = s.ok;
  return s.R;
}

void fill_residuals(FineResult& out, FineProblem& prob, const Fit& f, bool release) {
  const ObsList& obs = prob.sightings();
  out.residuals.clear();
  out.residuals.reserve(obs.size());
  double sum2 = 0;
  out.chi2 = 0;
  out.used = 0;
  const Mat3 R = f.p.R();
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const Obs& o = obs[k];
    const Eigen::Vector2d r = residual_of(o, R, f.p.terms);
    SightingResidual sr;
    sr.id = obs.id(k);
    sr.line = o.line;
    sr.az_deg = rad_to_deg(r[0]);
    sr.el_deg = rad_to_deg(r[1]);
    sr.total_deg = rad_to_deg(r.norm());
    sr.normalized = (o.W() * r).norm();
    sr.outlier = !f.inlier[k];
    if (f.inlier[k]) {
      sum2 += r.squaredNorm();
      out.chi2 += sr.normalized * sr.normalized;
      ++out.used;
    }
    out.residuals.push_back(std::move(sr));
    if (release && (k + 1) % kObsBlock == 0) prob.release_block(k / kObsBlock);
  }
  out.excluded = obs.size() - out.used;
  out.rms_deg = out.used ? rad_to_deg(std::sqrt(sum2 / out.used)) : 0.0;
}

std::vector<std::size_t> indices_of(const std::vector<bool>& mask) {
  std::vector<std::size_t> idx;
  for (std::size_t k = 0; k < mask.size(); ++k)
    if (mask[k]) idx.push_back(k);
  return idx;
}

bool has_rates(const ObsList& obs) {
  return std::any_of(obs.begin(), obs.end(), [](const Obs& o) { return o.has_rates; });
}


}  // namespace tcal::fine_detail
