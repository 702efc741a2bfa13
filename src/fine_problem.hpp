#pragma once
// Internal to the fine calibration: the residual of a sighting and its
// Jacobian, FineProblem (the sightings and the state the passes share,
// under its keys), the passes over them on two threads, the normal
// equations and one solve (levenberg_marquardt.hpp). Conventions:
// fine_sightings.hpp.
#include <ceres/jet.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <exception>
#include <functional>
#include <optional>
#include <thread>
#include <vector>

#include "fine_parameters.hpp"
#include "tcal/levenberg_marquardt.hpp"

namespace tcal::fine_detail {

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

std::vector<std::size_t> indices_of(const std::vector<bool>& mask);

}  // namespace tcal::fine_detail
