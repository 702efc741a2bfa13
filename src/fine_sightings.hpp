#pragma once
// Internal to the fine calibration (src/fine*.cpp): the prepared sightings.
//
// Conventions (fine.hpp): a sighting k gives the target direction in the INS
// frame, i_k = T_n_i(H_k, P_k, R_k) u(A_nk, E_nk), and the measured LOS in t
// from the encoders through the mount model, w_k; the residual is
// E_k (T_i_t i_k − w_k): predicted minus measured LOS in the tangent plane at
// the measured LOS, rows (azimuth × cos E, elevation), radians inside.
// Rooms: fine_sightings (the records) < fine_parameters (what is estimated)
// < fine_problem (residual, whitening, normal equations, one solve) <
// fine_fit (the estimators' interfaces: robust fit, noise, terms,
// covariance, diagnostics).
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <iterator>
#include <memory>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "tcal/angle.hpp"
#include "tcal/fine.hpp"
#include "tcal/mount_model.hpp"
#include "tcal/noise_model.hpp"
#include "tcal/rotation.hpp"
#include "tcal/sightings.hpp"

namespace tcal::fine_detail {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Terms = std::array<double, kMountTermCount>;
using TermMask = std::array<bool, kMountTermCount>;

/// Terms fitted in `m` (inline: the passes ask once a sighting).
inline int count_fitted(const TermMask& m) {
  int n = 0;
  for (bool b : m) n += b;
  return n;
}

/// Groups of the noise model whose scale the fit estimates (variance
/// components): the INS attitude (heading, pitch, roll) and the line of
/// sight (tracker, encoders, target angles or positions). Within a group
/// the given figures fix the ratios; between groups only the data do.
enum NoiseGroup { kInsGroup = 0, kLosGroup = 1 };
inline constexpr int kNoiseGroups = 2;

/// What a sighting's target direction in i is made of, kept only for the
/// sightings whose direction the fit can move: those with INS rates (the
/// latency) and, when the lever arm is estimated, those with a range.
struct DirectionSource {
  Vec3 att_deg = Vec3::Zero();     // H, P, R as logged (INS time)
  Vec3 rate_deg_s = Vec3::Zero();  // Ḣ, Ṗ, Ṙ; zero without rate columns
  Vec3 v_n = Vec3::Zero();  // unit u_n, or target − centre(L₀) in metres when near
  Vec3 lever0_i = Vec3::Zero();       // L₀, the lever arm the target was read with
  Vec3 sigma_att_rad = Vec3::Zero();  // the noise model's σ of H, P, R
};

/// One sighting prepared for the fit. At 10⁶ sightings these records are
/// most of the fit's memory, and every pass streams them: only what the
/// passes need is kept (about 270 bytes), the rest is derived.
struct Obs {
  // What every pass reads comes first, in the record's first two cache
  // lines: a pass streams 10⁶ records, and the lines it skips need not be
  // fetched.
  /// Target direction in i, T_n_i u_n, at the latency and lever arm of the
  /// parameters last given to FineProblem::set_directions().
  Vec3 u_i;
  double sin_az = 0, cos_az = 1, sin_el = 0, cos_el = 1;

 private:
  std::array<double, 3> w_{1.0, 0.0, 1.0};
  // The cache is keyed by a 64-bit fingerprint of the terms rather than a
  // copy of them (128 bytes a sighting): two term sets that differ share a
  // fingerprint with probability 2⁻⁶³. Fingerprints are never 0, the key
  // of an empty cache.
  mutable std::uint64_t cached_key_ = 0;
  mutable Vec3 cached_w_ = Vec3::Zero();

 public:
  double az = 0, el = 0;  // encoder readings, rad
  double sigma_target = 0;  // rad, each axis on the sky
  /// Covariance of u_i from the INS attitude at the given figures,
  /// G diag(σ_H², σ_P², σ_R²) Gᵀ with G = ∂u_i/∂(H, P, R): lower triangle
  /// (00, 10, 20, 11, 21, 22). The target's own error needs no storage: it
  /// moves u_i east and up on the sky, whose outer products sum to I − u uᵀ.
  std::array<double, 6> S_att{};
  /// The source of u_i when the fit can move it (DirectionSource), else null.
  std::unique_ptr<const DirectionSource> src;
  // Identity of the sighting, for the residual table and the track test
  // (its id is kept by the ObsList: a string a sighting is 32 bytes).
  std::size_t line = 0;
  std::int64_t time_utc_ns = 0;
  bool has_time = false;
  bool has_rates = false;  // the row carries INS rates
  bool near = false;       // the target has a range (positions)

  /// Rows: the tangent basis (azimuth, elevation) at the encoder direction.
  Eigen::Matrix<double, 2, 3> E() const {
    Eigen::Matrix<double, 2, 3> e;
    e << cos_az, -sin_az, 0, -sin_el * sin_az, -sin_el * cos_az, cos_el;
    return e;
  }
  /// Whitening: W Σ Wᵀ = I, lower triangular.
  Eigen::Matrix2d W() const {
    Eigen::Matrix2d w;
    w << w_[0], 0.0, w_[1], w_[2];
    return w;
  }
  void set_W(const Eigen::Matrix2d& w) { w_ = {w(0, 0), w(1, 0), w(1, 1)}; }
  /// Residual covariance of noise group g at the given figures (symmetric).
  Eigen::Matrix2d Q(int g) const {
    Eigen::Matrix2d q;
    q << q_[g][0], q_[g][1], q_[g][1], q_[g][2];
    return q;
  }
  void set_Q(int g, const Eigen::Matrix2d& q) { q_[g] = {q(0, 0), q(1, 0), q(1, 1)}; }
  /// The share of Q(kLosGroup) that the target's position error makes (a
  /// target with a range; zero for the others), at the given figures.
  Eigen::Matrix2d Qp() const {
    Eigen::Matrix2d q;
    q << qp_[0], qp_[1], qp_[1], qp_[2];
    return q;
  }
  void set_Qp(const Eigen::Matrix2d& q) { qp_ = {q(0, 0), q(1, 0), q(1, 1)}; }

  /// The measured LOS under `terms`, cached for the last terms asked for:
  /// the fit evaluates it for fixed terms far more often than the terms
  /// change.
  const Vec3& measured(const Terms& terms) const;
  /// ∂(measured LOS)/∂(encoder az, el) under `terms`, not cached: only the
  /// noise propagation asks for it, once a sighting per re-whitening.
  Eigen::Matrix<double, 3, 2> measured_derivatives(const Terms& terms) const;
  /// The measured LOS w under `terms` and its derivatives in the `fitted`
  /// terms, columns in table (FreeSet) order; returns their count.
  int measured_columns(const Terms& terms, const TermMask& fitted, Vec3& w,
                       Eigen::Matrix<double, 3, kMountTermCount>& dW) const;
  // All three evaluate mount_los() in doubles from the stored sines and
  // cosines of the encoder angles and those of the constant terms (IE, CA,
  // NPAE), the shift terms' bases by multiple angles: the only trig a
  // sighting costs is the sine and cosine of a shifted angle (A′ when an
  // azimuth shift is non-zero, E′ when an elevation shift is), none with
  // IE, CA and NPAE alone. Equal to mount_los() to rounding.

 private:
  std::array<std::array<double, 3>, kNoiseGroups> q_{};
  std::array<double, 3> qp_{};
  static std::uint64_t fingerprint(const Terms& terms);
};

/// The prepared sightings, in fixed blocks of kObsBlock: growing them one by
/// one as a file is read never copies them (a vector's doubling holds 1.5×
/// its size while it moves), and a block is what one chunk of a pass over
/// them (reduce_chunks) walks.
inline constexpr std::size_t kObsBlockShift = 11;
inline constexpr std::size_t kObsBlock = std::size_t{1} << kObsBlockShift;
class ObsList {
 public:
  template <bool Const>
  class Iter {
   public:
    using iterator_category = std::forward_iterator_tag;
    using value_type = Obs;
    using difference_type = std::ptrdiff_t;
    using List = std::conditional_t<Const, const ObsList, ObsList>;
    using reference = std::conditional_t<Const, const Obs&, Obs&>;
    using pointer = std::conditional_t<Const, const Obs*, Obs*>;
    Iter() = default;
    Iter(List* l, std::size_t k) : l_(l), k_(k) {}
    reference operator*() const { return (*l_)[k_]; }
    pointer operator->() const { return &(*l_)[k_]; }
    Iter& operator++() { return ++k_, *this; }
    Iter operator++(int) { Iter t = *this; ++k_; return t; }
    bool operator==(const Iter& o) const { return k_ == o.k_; }

   private:
    List* l_ = nullptr;
    std::size_t k_ = 0;
  };
  ObsList() = default;
  std::size_t size() const { return n_; }
  bool empty() const { return n_ == 0; }
  void reserve(std::size_t n) {
    blocks_.reserve((n + kObsBlock - 1) / kObsBlock);
    id_end_.reserve(n);
  }
  /// Appends a sighting and its id.
  void push_back(Obs o, std::string_view id) {
    if (n_ % kObsBlock == 0) {
      blocks_.emplace_back();
      blocks_.back().reserve(kObsBlock);
    }
    blocks_.back().push_back(std::move(o));
    ids_.append(id);
    id_end_.push_back(ids_.size());
    ++n_;
  }
  /// The id of sighting k (the `id` column, or its row number).
  std::string_view id(std::size_t k) const {
    const std::size_t b = k == 0 ? 0 : id_end_[k - 1];
    return std::string_view(ids_).substr(b, id_end_[k] - b);
  }
  Obs& operator[](std::size_t k) { return blocks_[k >> kObsBlockShift][k & (kObsBlock - 1)]; }
  const Obs& operator[](std::size_t k) const {
    return blocks_[k >> kObsBlockShift][k & (kObsBlock - 1)];
  }
  /// Frees block `b` (sightings b·kObsBlock …): for the last pass over
  /// them, which need not hold its output beside all of them.
  void release_block(std::size_t b) { std::vector<Obs>().swap(blocks_[b]); }
  Obs& front() { return (*this)[0]; }
  const Obs& front() const { return (*this)[0]; }
  Iter<false> begin() { return {this, 0}; }
  Iter<false> end() { return {this, n_}; }
  Iter<true> begin() const { return {this, 0}; }
  Iter<true> end() const { return {this, n_}; }

 private:
  std::vector<std::vector<Obs>> blocks_;
  std::size_t n_ = 0;
  // The ids end to end, and where each ends: 8 bytes and its characters a
  // sighting.
  std::string ids_;
  std::vector<std::size_t> id_end_;
};

/// The vehicle attitudes of the sightings, for the diagnostics: the
/// prepared sightings keep them only where the fit needs them.
struct AttitudeSpan {
  bool any = false;
  Attitude first;
  /// Largest difference from the first sighting's attitude, any angle, deg.
  double spread_deg = 0;
  /// Every attitude exactly 0 (a fixed mount, e.g. a telescope).
  bool all_zero = true;
  void add(const Attitude& a);
};

/// What of a sighting's direction the fit can move: the latency (through
/// INS rates) and the lever arm (through a range). A sighting keeps the
/// source of its direction (DirectionSource) only for what can move.
struct Movable {
  bool latency = true;
  bool lever_arm = true;
};
/// What the fit of `opt` can move: the latency when ml estimates it (none
/// given), the lever arm when ml is asked to estimate it.
Movable movable(const FineOptions& opt);

/// Throws tcal::InputError for a sighting without encoder or target.
void check_preparable(const Sighting& s);
/// One sighting prepared at the latency `latency_s` and with the lever arm
/// `lever_arm_i_m` its position target was read with, its direction's
/// source kept for what `moves` allows. Throws tcal::InputError for a
/// sighting without encoder or target.
Obs prepare_one(const Sighting& s, const NoiseModel& nm, double latency_s,
                const Vec3& lever_arm_i_m, Movable moves);
/// prepare_one() of every sighting, appended to `obs`.
void append_prepared(ObsList& obs, const std::vector<Sighting>& sightings, const NoiseModel& nm,
                     double latency_s, const Vec3& lever_arm_i_m, Movable moves);
/// prepare_one() of every sighting.
ObsList prepare(const std::vector<Sighting>& sightings, const NoiseModel& nm,
                double latency_s = 0.0, const Vec3& lever_arm_i_m = Vec3::Zero(),
                Movable moves = {});

/// Target direction in i of the source `d` at latency `tau` (s) and lever
/// arm `lever` (3 values, frame i, m) for any scalar (eq. 7 with the attitude taken to the turntable's instant,
/// attitude_at()).
template <typename T>
Eigen::Matrix<T, 3, 1> direction_i(const DirectionSource& d, bool near, const T& tau,
                                   const T* lever) {
  const T H = T(deg_to_rad(d.att_deg[0])) + T(d.rate_deg_s[0] * deg_to_rad(1.0)) * tau;
  const T P = T(deg_to_rad(d.att_deg[1])) + T(d.rate_deg_s[1] * deg_to_rad(1.0)) * tau;
  const T R = T(deg_to_rad(d.att_deg[2])) + T(d.rate_deg_s[2] * deg_to_rad(1.0)) * tau;
  const Eigen::Matrix<T, 3, 3> T_n_i = euler_to_matrix_t(T(-H), P, R);
  Eigen::Matrix<T, 3, 1> v = T_n_i * d.v_n.cast<T>();
  if (!near) return v;
  for (int k = 0; k < 3; ++k) v[k] += T(d.lever0_i[k]) - lever[k];
  return v / v.norm();
}

/// Sets u_i and S_att of `o`, which keeps a DirectionSource, at the
/// latency `latency_s` and the lever arm `lever_i_m` (FineProblem::set_directions()).
void move_direction(Obs& o, double latency_s, const Vec3& lever_i_m);
/// Whether any sighting carries INS rates (the latency shows only through them).
bool has_rates(const ObsList& obs);

}  // namespace tcal::fine_detail
