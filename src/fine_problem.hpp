#pragma once
// Internal to the fine calibration (src/fine*.cpp): the prepared sightings,
// the parameter blocks, the residual and its whitening, and one solve.
//
// Conventions (fine.hpp): a sighting k gives the target direction in the INS
// frame, i_k = T_n_i(H_k, P_k, R_k) u(A_nk, E_nk), and the measured LOS in t
// from the encoders through the mount model, w_k; the residual is
// E_k (T_i_t i_k − w_k): predicted minus measured LOS in the tangent plane at
// the measured LOS, rows (azimuth × cos E, elevation), radians inside.
#include <ceres/ceres.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cstdint>
#include <exception>
#include <functional>
#include <iterator>
#include <memory>
#include <optional>
#include <type_traits>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "tcal/angle.hpp"
#include "tcal/fine.hpp"
#include "tcal/levenberg_marquardt.hpp"
#include "tcal/mount_model.hpp"
#include "tcal/noise_model.hpp"
#include "tcal/parameter_block.hpp"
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

/// The parameters a fit estimates beyond the rotation (always free): the
/// mount terms marked, the latency, the lever arm. All of them share one
/// packed block of the cost, in this order (terms in table order, latency,
/// lever x, y, z).
struct FreeSet {
  TermMask terms{};
  bool latency = false;
  bool lever_arm = false;
  /// Size of the packed block.
  int extra() const { return count_fitted(terms) + (latency ? 1 : 0) + (lever_arm ? 3 : 0); }
  /// Every free scalar: the rotation's three and the packed block.
  int count() const { return 3 + extra(); }
  /// Whether the target direction in i depends on the free parameters.
  bool moves_direction() const { return latency || lever_arm; }
  bool operator==(const FreeSet&) const = default;
};

/// Groups of the noise model whose scale the fit estimates (variance
/// components): the INS attitude (heading, pitch, roll) and the line of
/// sight (tracker, encoders, target angles or positions). Within a group
/// the given figures fix the ratios; between groups only the data do.
enum NoiseGroup { kInsGroup = 0, kLosGroup = 1 };
inline constexpr int kNoiseGroups = 2;
/// Variance factors of the groups: Σ_k = Σ_g θ_g Q_{k,g}, Q at the given noise.
/// The line-of-sight group holds the targets' position error (vehicle GNSS
/// and target survey, ∝ 1/range) beside the angular ones; when the data
/// tell the two apart (fine_noise.cpp), the position share Qp_k has its own
/// factor: Σ_k = θ_INS Q_INS + θ_LOS (Q_LOS − Qp) + θ_pos Qp.
struct NoiseScale {
  std::array<double, kNoiseGroups> theta{1.0, 1.0};
  /// θ_pos; 0: none of its own (the positions share θ_LOS).
  double position = 0;
  /// Every factor times `c` (the ratios kept).
  void scale_by(double c) {
    for (double& t : theta) t *= c;
    position *= c;
  }
  bool operator==(const NoiseScale&) const = default;
};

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

/// The parameter blocks of the fit. Each block is declared once, in
/// block_table(): its name, unit, the names of its parameters and where
/// its values live; everything that reports parameters walks that table.
struct Params {
  std::array<double, 4> q{0, 0, 0, 1};  // block T_i_t: Eigen quaternion (x, y, z, w)
  Terms terms{};                        // block mount: every term, fitted or fixed
  double latency_s = 0.0;               // block time
  std::array<double, 3> lever_i_m{0, 0, 0};  // block lever_arm (frame i)
  Mat3 R() const { return Eigen::Quaterniond(q[3], q[0], q[1], q[2]).toRotationMatrix(); }
  void set_R(const Mat3& R);
};
/// The parameters before any fit: the seed terms, the given (or zero)
/// latency and the given lever arm, identity rotation.
Params start_params(const FineOptions& opt);

/// One scalar of the parameter blocks, as the fit sees it.
struct FreeParameter {
  const char* block;
  std::string name;
  const char* unit;
  double to_unit;  // internal (rad) → unit
};
/// The fitted parameters in covariance order: the rotation's tangent
/// (rot_x, rot_y, rot_z), then the packed block (FreeSet).
std::vector<FreeParameter> free_parameters(const FreeSet& fitted);
/// Every parameter (fixed ones too) with values and 1σ from `cov`; the
/// time and lever-arm blocks only when `with_time`/`with_lever` (a model
/// without rates or near targets has no use for them).
ParameterSet parameter_set(const Params& p, const FreeSet& fitted, const Eigen::MatrixXd& cov,
                           bool with_time, bool with_lever);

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
/// Tangent δ of Ceres' EigenQuaternionManifold is half the rotation angle:
/// q' = [cos|δ|, sin|δ| δ/|δ|] ⊗ q, a rotation of 2δ applied on the left.
constexpr double kTangentToRotation = 2.0;

/// Unwhitened residual (radians) for any scalar: rotation `q` (x, y, z, w)
/// and the full term vector.
template <typename T>
void residual_t(const Obs& o, const Eigen::Matrix<T, 3, 1>& u_i, const T* q, const T* terms, T* r) {
  const Eigen::Quaternion<T> Q(q[3], q[0], q[1], q[2]);
  const Eigen::Matrix<T, 3, 1> v = Q * u_i;
  T w[3];
  mount_los(terms, T(o.az), T(o.el), w);
  const Eigen::Matrix<T, 3, 1> d(v[0] - w[0], v[1] - w[1], v[2] - w[2]);
  r[0] = o.E().row(0).cast<T>().dot(d);
  r[1] = o.E().row(1).cast<T>().dot(d);
}

/// Residual of `o` for the rotation `R` = T_i_t and the mount terms.
Eigen::Vector2d residual_of(const Obs& o, const Mat3& R, const Terms& terms);
/// Squared Mahalanobis length of the residual under the current whitening.
double normalized2(const Obs& o, const Mat3& R, const Terms& terms);
/// normalized2() of every sighting, computed on two threads.
std::vector<double> normalized2_all(const ObsList& obs, const Mat3& R, const Terms& terms);
/// The fit's problem: the prepared sightings and the state every pass over
/// them shares, each part under the key it was computed at, so that no
/// caller tracks by hand whether it is current.
///  - directions: u_i and S_att at a latency and lever arm (for the
///    sightings that keep a DirectionSource; the others cannot move);
///  - covariances: each sighting's group covariances Q_g, Qp at a rotation,
///    terms and those directions, from the noise model the sightings were
///    prepared with (its INS σ are already in S_att);
///  - whitening: W with W Σ Wᵀ = I, Σ = Σ_g θ_g Q_g, at the covariances and
///    a noise scale.
/// Each setter streams the sightings only when its key changed: asking for
/// the state one already has costs nothing, and recomputing it would give
/// the same numbers bit for bit. The estimators (fine_robust, fine_noise,
/// fine_terms, fine_covariance) and the planner change the sightings only
/// through it; passes read them through sightings(), under the state last
/// set. The whitening may be set at other parameters than those a pass
/// evaluates (a solve holds it over its iterations; candidates compare
/// under one): the passes take it as it is.
class FineProblem {
 public:
  /// Takes the sightings prepared with `nm` (prepare()); nothing is
  /// computed until a setter asks.
  FineProblem(ObsList obs, NoiseModel nm) : obs_(std::move(obs)), nm_(std::move(nm)) {}
  const ObsList& sightings() const { return obs_; }
  std::size_t size() const { return obs_.size(); }
  const NoiseModel& noise() const { return nm_; }

  /// Directions at the latency and lever arm of `p`.
  void set_directions(const Params& p);
  /// Covariances at the rotation and terms of `p` (and the directions as
  /// they are), whitening under `scale`.
  void whiten(const Params& p, const NoiseScale& scale);
  /// Covariances at `p` only; the whitening stays as it was until
  /// rescale() (estimate_noise() whitens at the scale it finds).
  void set_covariances(const Params& p);
  /// Whitening from the covariances as they are, under `scale`.
  void rescale(const NoiseScale& scale);
  /// Frees block `b` of the sightings (ObsList::release_block): for the
  /// fit's last pass, fill_residuals().
  void release_block(std::size_t b) { obs_.release_block(b); }

 private:
  struct DirectionKey {
    double latency_s;
    std::array<double, 3> lever_i_m;
    bool operator==(const DirectionKey&) const = default;
  };
  struct CovarianceKey {
    std::array<double, 4> q;
    Terms terms;
    std::optional<DirectionKey> directions;  // none: as prepared
    bool operator==(const CovarianceKey&) const = default;
  };
  struct WhiteningKey {
    CovarianceKey covariances;
    NoiseScale scale;
    bool operator==(const WhiteningKey&) const = default;
  };
  CovarianceKey covariance_key(const Params& p) const { return {p.q, p.terms, directions_}; }

  ObsList obs_;
  NoiseModel nm_;
  std::optional<DirectionKey> directions_;     // none: as prepared
  std::optional<CovarianceKey> covariances_;   // none: never computed
  std::optional<WhiteningKey> whitening_;      // none: never computed
};

/// x ⊞ Δ for the fitted parameters in free_parameters() order: the rotation
/// by Ceres' EigenQuaternionManifold::Plus (Δ's first three values the
/// tangent), the packed block by addition.
Params plus(const Params& p, const Eigen::VectorXd& delta, const FreeSet& fitted);

/// ∂residual/∂(fitted parameters) of one sighting (2 × free count, radians),
/// by automatic differentiation, the rotation through the manifold tangent.
Eigen::MatrixXd residual_jacobian(const Obs& o, const Params& p, const FreeSet& fitted);

/// Most free scalars a fit can have: rotation, every term, latency, lever arm.
inline constexpr int kMaxFree = 3 + kMountTermCount + 1 + 3;
/// A 2 × u Jacobian without heap allocation.
using JacobianRows = Eigen::Matrix<double, 2, Eigen::Dynamic, 0, 2, kMaxFree>;
/// The unwhitened residual of `o` at `p` (the latency and lever arm of `p`
/// when they are fitted, else `o.u_i`) and residual_jacobian() in one
/// evaluation, no allocation: the inner loop of every
/// pass over the sightings.
/// `R` is p.R(), computed once per pass by the caller. The rotation's
/// columns are in closed form, the terms' too (Obs::measured_columns) when
/// the fit does not move the directions; the latency's and lever arm's,
/// and the terms' beside them, by jets.
void residual_and_jacobian(const Obs& o, const Params& p, const Mat3& R, const FreeSet& fitted,
                           Eigen::Vector2d& r, JacobianRows& J);

/// H += Jᵀ X J on the lower triangle of the u × u column-major `H`, for a
/// 2 × u column-major `J` and the symmetric 2 × 2 X = (x00, x01; x01, x11):
/// the inner loop of the normal equations, written out because Eigen's
/// dynamic products cost more than the arithmetic at these sizes.
template <int U>
inline void add_sandwich_n(double* H, int u_run, const double* J, double x00, double x01,
                           double x11) {
  const int u = U > 0 ? U : u_run;
  for (int c = 0; c < u; ++c) {
    const double y0 = x00 * J[2 * c] + x01 * J[2 * c + 1];
    const double y1 = x01 * J[2 * c] + x11 * J[2 * c + 1];
    double* h = H + static_cast<std::ptrdiff_t>(c) * u;
    for (int r = c; r < u; ++r) h[r] += J[2 * r] * y0 + J[2 * r + 1] * y1;
  }
}
/// `f(std::integral_constant<int, U>{})` with U = u for the common numbers
/// of free parameters (3–6) and U = 0 (the number at run time) otherwise: a
/// row kernel compiled apart for each, so that its loops unroll (the same
/// operations in the same order).
template <typename F>
inline void with_size(int u, const F& f) {
  switch (u) {
    case 3: return f(std::integral_constant<int, 3>{});
    case 4: return f(std::integral_constant<int, 4>{});
    case 5: return f(std::integral_constant<int, 5>{});
    case 6: return f(std::integral_constant<int, 6>{});
    default: return f(std::integral_constant<int, 0>{});
  }
}
inline void add_sandwich(double* H, int u, const double* J, double x00, double x01, double x11) {
  with_size(u, [&](auto U) { add_sandwich_n<decltype(U)::value>(H, u, J, x00, x01, x11); });
}
/// The full matrix from its lower triangle.
inline void symmetrize_lower(Eigen::MatrixXd& H) {
  for (int c = 0; c < H.cols(); ++c)
    for (int r = c + 1; r < H.rows(); ++r) H(c, r) = H(r, c);
}

/// Sightings per chunk of a pass (reduce_chunks).
inline constexpr std::size_t kChunk = kObsBlock;
/// Σ over [0, n) of `body(begin, end, acc)` run on fixed chunks of kChunk
/// sightings on two threads; the chunks' sums are added in chunk order, so
/// the result is the same bit for bit whatever thread ran which chunk.
/// `Acc` needs `+=`; `zero` is its neutral value.
template <typename Acc, typename Body>
Acc reduce_chunks(std::size_t n, const Acc& zero, const Body& body) {
  const std::size_t chunks = (n + kChunk - 1) / kChunk;
  std::vector<Acc> part(chunks, zero);
  auto run = [&](std::size_t first, std::size_t step, std::exception_ptr& err) {
    try {
      for (std::size_t c = first; c < chunks; c += step)
        body(c * kChunk, std::min(n, (c + 1) * kChunk), part[c]);
    } catch (...) {
      err = std::current_exception();
    }
  };
  std::exception_ptr e0, e1;
  if (chunks > 1) {
    std::thread t(run, 1, 2, std::ref(e1));
    run(0, 2, e0);
    t.join();
  } else {
    run(0, 1, e0);
  }
  if (e0) std::rethrow_exception(e0);
  if (e1) std::rethrow_exception(e1);
  Acc total = zero;
  for (const Acc& a : part) total += a;
  return total;
}

/// `body(begin, end)` on the same chunks and threads as reduce_chunks(),
/// for passes that write each sighting's own result and sum nothing.
template <typename Body>
void for_each_chunk(std::size_t n, const Body& body) {
  reduce_chunks(n, 0, [&](std::size_t b, std::size_t e, int&) { body(b, e); });
}

/// The normal equations (levenberg_marquardt.hpp) of the whitened residuals
/// over the masked sightings at `p`: H = Σ ρ′ AᵀA, g = Σ ρ′ Aᵀe,
/// cost = ½ Σ ρ(|e|²), A = W J, e = W r, ρ the Cauchy loss (scale 3) when
/// `robust_loss`, else ρ(s) = s. Gauss–Newton's information matrix: its
/// inverse is the covariance.
NormalEquations normal_equations(const ObsList& obs, const std::vector<bool>& mask,
                                 const Params& p, const FreeSet& fitted, bool robust_loss);
/// Gaussian priors on the mount terms (FineOptions::term_prior_deg): the
/// mean (the seed) and σ in rad, 0 for none.
struct TermPrior {
  Terms mean{};
  Terms sigma{};
};
/// The priors `opt` gives: finite σ > 0 of term_prior_deg (NaN and +inf are
/// none), centred on the seed.
TermPrior term_prior(const FineOptions& opt);
/// Adds the prior's information on the fitted terms to normal equations of
/// `fitted` at `p`: H += 1/σ², g += (θ − μ)/σ², cost += ½ ((θ − μ)/σ)².
void add_prior(NormalEquations& ne, const Params& p, const FreeSet& fitted, const TermPrior& prior);

/// The covariance from the information H as Ceres' DENSE_SVD covariance
/// gives it: the inverse, or the pseudo-inverse without the eigenvalues
/// below 1e-14 of the largest (singular values below 1e-7); empty when H is
/// zero or not finite.
Eigen::MatrixXd covariance_from_information(const Eigen::MatrixXd& H);

/// Least squares over the masked sightings (Cauchy loss when `robust_loss`):
/// minimize() (levenberg_marquardt.hpp, default SolverOptions) on the
/// normal equations accumulated over the sightings in one pass per
/// iteration (normal_equations(); memory does not grow with their number),
/// the rotation on the tangent of Ceres' quaternion manifold
/// (kTangentToRotation, plus()) and the packed block free. With `optimize`
/// false only the covariance at `p` is computed.
/// Returns the solver's status; `cov` (if given) receives the covariance of
/// free_parameters(fitted) in internal units, or is emptied when singular.
/// When the latency or the lever arm moved, the directions are refreshed.
/// With `prior`, its information is added (the posterior mode and covariance).
SolverStatus solve(FineProblem& prob, const std::vector<bool>& mask, const FreeSet& fitted,
                   bool robust_loss, Params& p, Eigen::MatrixXd* cov, bool optimize = true,
                   const TermPrior* prior = nullptr);

/// Weighted SVD (Wahba) rotation over the sightings `idx`.
Mat3 weighted_svd_rotation(const ObsList& obs, const std::vector<std::size_t>& idx,
                           const Terms& terms, bool* ok = nullptr);

/// A fit with one set of fitted terms.
struct Fit {
  Params p;
  FreeSet fitted;
  std::vector<bool> inlier;
  SolverStatus status;
  double chi2 = 0;         // over the inliers
  double capped_chi2 = 0;  // Σ min(d², cut) over all: comparable across fits
  Eigen::MatrixXd cov;     // free_parameters(fitted) order, internal units
  bool cov_ok = false;
  NoiseScale scale;        // the variance factors the fit used
  std::string noise_method = "given";
  std::array<double, kNoiseGroups> noise_redundancy{0.0, 0.0};
  PositionNoise positions;  // NoiseEstimate::positions
  std::size_t consensus = 0;  // sightings the robust start found consistent
  /// Serial correlation of the residuals in file order (account_for_serial_correlation):
  /// integrated autocorrelation time in sightings (1: none found) and the
  /// lags it spans.
  double correlation_time = 1.0;
  int correlation_lags = 0;
  /// The fit's first robust round: the parameters its solve (from every
  /// sighting, with the Cauchy loss when robust) reached, the sightings the
  /// exclusion at its end kept, the solve's status and the scale it ran at.
  struct FirstRound {
    Params p;
    std::vector<bool> kept;
    SolverStatus status;
    NoiseScale scale;
  };
  std::optional<FirstRound> first_round;
  /// The priors the fit had (term_prior()).
  TermPrior prior;
  /// Physical terms the selection left out because a fitted parameter
  /// cannot be told apart from them (it absorbs them): the covariance
  /// allows for what they could be (account_for_absorbed_terms()).
  TermMask absorbed{};
  /// With absorbed terms: the parameters and covariance the predicted
  /// pointing σ is taken from (the fitted and the absorbed terms); empty:
  /// `fitted` and `cov`.
  FreeSet pointing_set;
  Eigen::MatrixXd pointing_cov;
};

/// How the noise scale was found (fine_noise.cpp).
struct NoiseEstimate {
  NoiseScale scale;
  std::string method;  // "variance components", "common factor", "given"
  std::array<double, kNoiseGroups> redundancy{0.0, 0.0};
  /// The positions apart or not, and why (factor = scale.position).
  PositionNoise positions;
};
/// Estimates the variance factors from the inliers of `f` at its parameters,
/// the covariances set at f.p and the whitening left at f.p and the estimate
/// (REML variance components: the fixed point of Förstner's step, found by
/// a safeguarded secant on the log ratio of the factors; a common factor
/// when a group's redundancy is too small to tell it from the other; the
/// given noise when the whole redundancy is).
NoiseEstimate estimate_noise(FineProblem& prob, const Fit& f);
/// Robust common factor from the median normalised residual (χ²₂'s median
/// is 2 ln 2), for the start before any sighting is excluded.
NoiseScale median_scale(const ObsList& obs, const Params& p, NoiseScale s);

/// Robust or plain fit (robust_fit.cpp). Without `warm`, starts from the
/// weighted SVD (or the consensus start when robust); with `warm`, from that
/// fit's parameters. With `reuse_first_round`, `warm` a fit of the same
/// parameters at the same scale whose first round converged, that round
/// stands for this one's: this fit's would redo it from `warm`'s end
/// instead of its start, reaching the same minimum to the solver's
/// tolerance (1e-11) under a whitening a step away (warm's was taken at its
/// start); the later rounds re-judge every sighting.
Fit run_fit(FineProblem& prob, const FineOptions& opt, const FreeSet& fitted, bool ml,
            const Fit* warm = nullptr, bool estimate_scale = true,
            bool reuse_first_round = false);

/// Leave-one-out prediction error of the fit `f` (PRESS; Allen 1974),
/// from its hat matrix: with A_k = W J_k and e_k = W r_k a sighting's
/// whitened Jacobian and residual and C = (Σ AᵀA + prior)⁻¹ over the
/// inliers, the residual of sighting k under the fit without it is
/// (I − A_k C A_kᵀ)⁻¹ e_k, exact for a linear model and to first order
/// here. `capped` holds each sighting's squared length capped at `cut` (a
/// sighting the fit excluded counts its own capped length, so fits that
/// exclude different sightings compare on every sighting, as the capped χ²
/// does), their sum() is PRESS; `angle2_rad2` sums the pointing error the
/// fit without each inlier makes at it, the unwhitened W⁻¹(I − A C Aᵀ)⁻¹e
/// on the sky. Under the current whitening: candidates compare under one
/// (fine_terms.cpp).
struct LeaveOneOut {
  std::vector<double> capped;
  double angle2_rad2 = 0;
  std::size_t inliers = 0;
  double sum() const;
  /// RMS over the inliers of the leave-one-out pointing error, rad.
  double rms_rad() const { return inliers ? std::sqrt(angle2_rad2 / inliers) : 0.0; }
};
LeaveOneOut leave_one_out(const ObsList& obs, const Fit& f, double cut);
/// Most sightings judged or reported by leave-one-out: thousands are a track
/// or many sightings of a few targets, whose errors they share, and leaving
/// one out keeps its twins in (review_physical()).
inline constexpr std::size_t kLeaveOneOutMaxSightings = 5000;

/// Whether the data can carry term `t`: its basis stays within
/// ±kMaxTermBasis at every sighting (fine_terms.cpp).
bool term_supported(const ObsList& obs, MountTerm t);

/// Forward selection of mount terms by BIC and significance (fine_terms.cpp).
/// Appends to `warnings` each physical term left out because a fitted
/// parameter cannot be told apart from it on these sightings.
Fit select_terms(FineProblem& prob, const FineOptions& opt, Fit start, std::vector<std::string>& log,
                 std::vector<std::string>& warnings, std::optional<ModelReview>& review);

/// Successive sightings of a continuous track share their errors (tracker,
/// INS and target errors are not white at 50–100 Hz), which the classical
/// covariance ignores, making it too small by the correlation time. When
/// the sightings are a track (every one time-stamped, in time order) and
/// the whitened residuals of the inliers, in that order, are significantly
/// correlated at lag 1 (> 3/√n), their autocorrelation ρ_l is estimated up
/// to its first non-positive lag L and the covariance becomes the sandwich
/// C M C with M = Σ_k A_kᵀA_k + Σ_{l≤L} ρ_l Σ_k (A_kᵀA_{k+l} + A_{k+l}ᵀA_k),
/// A_k the whitened Jacobian (a heteroscedasticity-and-autocorrelation
/// consistent covariance whose kernel is the residuals' own autocorrelation;
/// Newey & West 1987 use a Bartlett kernel instead). Data with no serial
/// correlation keep the classical covariance (fine_covariance.cpp).
void account_for_serial_correlation(const ObsList& obs, Fit& f);

/// A mount term's tolerance when nothing else is known of it, 1σ: a
/// machined turntable's axis errors are arcminutes (3′ covers the simulated
/// campaigns' 0.02–0.05° and the MMT runs' largest, IE 49″). It stands for an
/// absorbed term, one the data cannot tell from a fitted parameter.
inline constexpr double kTermToleranceDeg = 0.05;
/// Widens the covariance of `f` by what its absorbed terms (Fit::absorbed),
/// held at their seeds, could be: each a tolerance T (a prior given for the
/// term, else kTermToleranceDeg) that moves the fitted parameters by the
/// alias matrix A = −H_ff⁻¹ H_fa, so f.cov += A T Aᵀ instead of taking the
/// terms as known (issue 31). The increment is added to f.cov, so a track's
/// serial-correlation sandwich is kept. Sets f.pointing_set/pointing_cov to
/// the fitted parameters and the absorbed terms together, for the predicted
/// pointing σ: where the sightings are, a fitted parameter and the term it
/// absorbs compensate. Returns false (f unchanged) when nothing is absorbed
/// or there is no covariance.
bool account_for_absorbed_terms(const ObsList& obs, Fit& f);

/// Fills the uncertainty of `out` from the fit (fine_covariance.cpp).
void fill_uncertainty(FineResult& out, const ObsList& obs, const Fit& f);

/// Geometry checks and warnings before the fit (fine_diagnostics.cpp);
/// throws tcal::ModelError for data that determine no rotation.
void check_geometry(const ObsList& obs, const AttitudeSpan& span,
                    std::vector<std::string>& warnings);
/// Warnings after the fit: correlations, weak rotation, χ² against the noise.
void fit_warnings(FineResult& out);
/// The lowest and highest encoder elevation of the sightings, degrees: where
/// a calibration whose terms stand for one another holds (the warnings).
std::pair<double, double> elevation_span_deg(const ObsList& obs);
/// Refuses (tcal::ModelError) a fit no calibration can come from: a
/// consensus of less than half the sightings, no redundancy, or parameters
/// the sightings do not determine (fine_diagnostics.cpp).
void refuse_hopeless(const ObsList& obs, const Fit& f, bool noise_given);
/// Refuses (tcal::ModelError) fitted parameters that the sightings (the
/// inliers, or all when `inlier` is empty) with the priors `prior` (if
/// any) do not determine at `p`.
void check_identifiable(const ObsList& obs, const Params& p, const FreeSet& fitted,
                        const std::vector<bool>& inlier, const TermPrior* prior = nullptr);

/// Residual table and summary of `f` into `out`. With `release` the
/// sightings are consumed: each block is freed once its rows are out, so
/// that the filled part of the table (80 bytes a row) and the sightings
/// (270) are never resident together; it must then be the fit's last use of
/// them.
void fill_residuals(FineResult& out, FineProblem& prob, const Fit& f, bool release = false);

std::vector<std::size_t> indices_of(const std::vector<bool>& mask);
/// Whether any sighting carries INS rates (the latency shows only through them).
bool has_rates(const ObsList& obs);

}  // namespace tcal::fine_detail
