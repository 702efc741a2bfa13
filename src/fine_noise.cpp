// The noise scale of the fine calibration, estimated from the data: the
// user's noise figures fix only the ratios within each group (INS attitude,
// line of sight); the fit finds each group's variance factor by Förstner's
// iterative variance-component estimation (fine_problem.hpp).
//
// With residuals v_k, weights P_k = Σ_k⁻¹, Σ_k = Σ_g θ_g Q_{k,g}, the design
// A_k = ∂r_k/∂x and N = Σ A_kᵀ P_k A_k, one step is
//   θ_g ← θ_g · (Σ_k v_kᵀ P_k Σ_{k,g} P_k v_k) / r_g,
//   r_g = Σ_k tr(P_k Σ_{k,g}) − tr(N⁻¹ A_kᵀ P_k Σ_{k,g} P_k A_k),
// r_g being the group's share of the redundancy (Σ_g r_g = 2n − u). It is
// the REML estimate at its fixed point.
//
// The step's output does not depend on the input's overall scale (P scales
// as 1/c, each quadratic form as 1/c, the redundancies not at all), so the
// fixed point is the root of one function of the log ratio x = log(θ_0/θ_1):
// h(x) = log(θ'_0/θ'_1) − x. Iterating the step converges only linearly, and
// sublinearly when the root is at the floor (a group with no noise of its
// own, or a misspecified model whose misfit one group absorbs): at 10⁶
// sightings 50 steps left the ratio moving by 2 % a step. The root is found
// instead by a secant method safeguarded by the bracket the floor gives.
#include <fmt/format.h>

#include <Eigen/Dense>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <optional>

#include "fine_fit.hpp"

namespace tcal::fine_detail {
namespace {

/// A group must carry this much redundancy to be told from the other.
constexpr double kMinGroupRedundancy = 20.0;
/// Below this total redundancy the given figures are kept.
constexpr double kMinRedundancy = 6.0;
/// A factor never falls below this share of the other group's variance:
/// keeps Σ_k positive definite when a group's true noise is nil.
constexpr double kFloor = 1e-6;
/// The estimate stays within 1e-5 … 1e5 of the given σ (factors 1e-10 …
/// 1e10): noise-free simulated data must not drive the weights to infinity.
constexpr double kMinFactor = 1e-10, kMaxFactor = 1e10;

void clamp(NoiseScale& s) {
  for (double& t : s.theta) t = std::clamp(t, kMinFactor, kMaxFactor);
  if (s.position > 0) s.position = std::clamp(s.position, kMinFactor, kMaxFactor);
}

/// The inliers of a fit in the basis that diagonalises both group
/// covariances: with L Lᵀ = Q_0 + Q_1 and L⁻¹Q_0L⁻ᵀ = U diag(e) Uᵀ, the
/// transform T = Uᵀ L⁻¹ gives T Q_0 Tᵀ = diag(e), T Q_1 Tᵀ = diag(1 − e),
/// so at any scale P = (θ_0 Q_0 + θ_1 Q_1)⁻¹ = Tᵀ diag(w) T with
/// w_i = 1/(θ_0 e_i + θ_1 (1 − e_i)). Each step then needs per row i of
/// B = T A only w_i: N = Σ w_i b_i b_iᵀ, M_0 = Σ θ_0 e_i w_i² b_i b_iᵀ.
/// Per inlier: B (2 × u, column-major) and (c = T v, e), streamed by every
/// step and freed after the estimate. B is kept in single precision: it
/// enters only the trace tr(N⁻¹M_g), which is u/2n of the redundancy, so
/// its 6e-8 relative rounding moves a factor by about u κ(N) 6e-8 / r of
/// itself (κ the condition of N, r the redundancy): below 1e-8 unless the
/// fit is near singular, which the identifiability check refuses. It halves
/// the design (at 10⁶ sightings, 48 of its 80 bytes a
/// sighting beside the prepared sightings' 270).
struct Design {
  std::size_t n = 0;  // inliers
  int u = 0;
  std::vector<float> B;      // 2u a sighting
  std::vector<double> ce;    // c_0, c_1, e_0, e_1 a sighting
  const float* b(std::size_t j) const { return B.data() + 2 * static_cast<std::size_t>(u) * j; }
  const double* c(std::size_t j) const { return ce.data() + 4 * j; }
};

/// The two components of each sighting's covariance the design separates:
/// `Q_0`, `Q_1` of a sighting, their sum positive definite.
using Components = void (*)(const Obs& o, const NoiseScale& at, Eigen::Matrix2d& Q0,
                            Eigen::Matrix2d& Q1);
/// The groups: INS attitude, line of sight (its positions' share in it).
void the_groups(const Obs& o, const NoiseScale&, Eigen::Matrix2d& Q0, Eigen::Matrix2d& Q1) {
  Q0 = o.Q(kInsGroup);
  Q1 = o.Q(kLosGroup);
}
/// The groups with the positions' share at the ratio `at.position` to the
/// rest of the line of sight's (after positions_apart(): the two groups
/// re-estimated with the positions' factor held).
void groups_with_positions(const Obs& o, const NoiseScale& at, Eigen::Matrix2d& Q0,
                           Eigen::Matrix2d& Q1) {
  Q0 = o.Q(kInsGroup);
  Q1 = o.Q(kLosGroup) + (at.position - 1.0) * o.Qp();
}
/// The positions apart: everything else at the scale `at`, and the
/// positions' share at at's LOS factor.
void position_share(const Obs& o, const NoiseScale& at, Eigen::Matrix2d& Q0,
                    Eigen::Matrix2d& Q1) {
  const Eigen::Matrix2d qp = o.Qp();
  Q0 = at.theta[kInsGroup] * o.Q(kInsGroup) + at.theta[kLosGroup] * (o.Q(kLosGroup) - qp);
  Q1 = at.theta[kLosGroup] * qp;
}

Design design_of(const ObsList& obs, const Fit& f, Components components = the_groups,
                 const NoiseScale& at = {}) {
  Design d;
  // The first inlier's row of each chunk of the sightings.
  std::vector<std::size_t> first((obs.size() + kChunk - 1) / kChunk + 1, 0);
  for (std::size_t k = 0; k < obs.size(); ++k) first[k / kChunk + 1] += f.inlier[k];
  for (std::size_t c = 1; c < first.size(); ++c) first[c] += first[c - 1];
  d.n = first.back();
  d.u = f.fitted.count();
  const std::size_t bu = 2 * static_cast<std::size_t>(d.u);
  d.B.resize(bu * d.n);
  d.ce.resize(4 * d.n);
  const Mat3 R = f.p.R();
  for_each_chunk(obs.size(), [&](std::size_t b, std::size_t e) {
    JacobianRows J;
    Eigen::Vector2d v;
    std::size_t j = first[b / kChunk];
    for (std::size_t k = b; k < e; ++k) {
      if (!f.inlier[k]) continue;
      const Obs& o = obs[k];
      residual_and_jacobian(o, f.p, R, f.fitted, v, J);
      Eigen::Matrix2d Q0, Q1;
      components(o, at, Q0, Q1);
      // Q_0 + Q_1 is positive definite wherever the whitening exists.
      const Eigen::Matrix2d L = (Q0 + Q1).llt().matrixL();
      const Eigen::Matrix2d Li = L.inverse();
      const Eigen::Matrix2d C0 = Li * Q0 * Li.transpose();
      // Closed form (2 × 2): the iterative solver cost a third of the pass.
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es;
      es.computeDirect(0.5 * (C0 + C0.transpose()));
      const Eigen::Matrix2d T = es.eigenvectors().transpose() * Li;
      Eigen::Map<Eigen::MatrixXf>(d.B.data() + bu * j, 2, d.u) = (T * J).cast<float>();
      const Eigen::Vector2d c = T * v;
      double* r = d.ce.data() + 4 * j;
      r[0] = c[0], r[1] = c[1];
      r[2] = std::clamp(es.eigenvalues()[0], 0.0, 1.0);
      r[3] = std::clamp(es.eigenvalues()[1], 0.0, 1.0);
      ++j;
    }
  });
  return d;
}

/// One pass of a step: N = Σ AᵀPA, M_0 = Σ AᵀP Σ_0 P A, the quadratic
/// form Σ vᵀP Σ_0 P v, Σ vᵀPv and the trace Σ tr(P Σ_0). The second
/// group's follow from Σ_0 + Σ_1 = Σ = P⁻¹: M_1 = N − M_0, its quadratic
/// form Σ vᵀPv − that of group 0, its trace 2n − that of group 0 (the
/// differences lose only absolute precision, ~1e-16 of the totals).
struct VceSums {
  Eigen::MatrixXd N, M0;
  double num0 = 0, vpv = 0, tr0 = 0;
  VceSums& operator+=(const VceSums& o) {
    N += o.N;
    M0 += o.M0;
    num0 += o.num0;
    vpv += o.vpv;
    tr0 += o.tr0;
    return *this;
  }
};

/// The sums of rows [b, e) of the design at the factors (t0, t1), for U
/// parameters (0: d.u at run time; with_size()).
template <int U>
void vce_rows(const Design& d, std::size_t b, std::size_t e, double t0, double t1, VceSums& acc) {
  const int u = U > 0 ? U : d.u;
  double* N = acc.N.data();
  double* M = acc.M0.data();
  for (std::size_t j = b; j < e; ++j) {
    const float* B = d.b(j);
    const double* c = d.c(j);
    const double* ev = c + 2;
    for (int i = 0; i < 2; ++i) {
      const double w = 1.0 / (t0 * ev[i] + t1 * (1.0 - ev[i]));
      const double beta = t0 * ev[i] * w * w;
      acc.vpv += w * c[i] * c[i];
      acc.num0 += beta * c[i] * c[i];
      acc.tr0 += t0 * ev[i] * w;
      // Lower triangles of N += w b bᵀ and M_0 += β b bᵀ, b = row i of B.
      for (int col = 0; col < u; ++col) {
        const double bc = double(B[2 * col + i]);
        const double wc = w * bc, pc = beta * bc;
        double* n = N + static_cast<std::ptrdiff_t>(col) * u;
        double* m = M + static_cast<std::ptrdiff_t>(col) * u;
        for (int row = col; row < u; ++row) {
          const double br = double(B[2 * row + i]);
          n[row] += wc * br;
          m[row] += pc * br;
        }
      }
    }
  }
}

/// One Förstner step at the scale `s`; returns the new factors and the
/// groups' redundancies. `ok` false when N is singular.
NoiseScale vce_step(const Design& d, const NoiseScale& s,
                    std::array<double, kNoiseGroups>& red, bool& ok) {
  const int u = d.u;
  const Eigen::MatrixXd Z = Eigen::MatrixXd::Zero(u, u);
  const double t0 = s.theta[0], t1 = s.theta[1];
  VceSums sum = reduce_chunks(d.n, VceSums{Z, Z, 0, 0, 0},
                              [&](std::size_t b, std::size_t e, VceSums& acc) {
    with_size(u, [&](auto U) { vce_rows<decltype(U)::value>(d, b, e, t0, t1, acc); });
  });
  symmetrize_lower(sum.N);
  symmetrize_lower(sum.M0);
  const double n2 = 2.0 * static_cast<double>(d.n);
  const std::array<Eigen::MatrixXd, kNoiseGroups> M{sum.M0, sum.N - sum.M0};
  const std::array<double, kNoiseGroups> nums{sum.num0, sum.vpv - sum.num0},
      trs{sum.tr0, n2 - sum.tr0};
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(sum.N);
  ok = ldlt.info() == Eigen::Success && ldlt.isPositive();
  NoiseScale next = s;
  if (!ok) return next;
  const Eigen::MatrixXd Ninv = ldlt.solve(Eigen::MatrixXd::Identity(u, u));
  for (int g = 0; g < kNoiseGroups; ++g) {
    // tr(N⁻¹ M_g) = Σ_k tr(N⁻¹ A_kᵀ P_k Σ_{k,g} P_k A_k).
    const double r = trs[g] - (Ninv * M[g]).trace();
    const double num = nums[g];
    red[g] = r;
    // A group without redundancy cannot be estimated (the caller falls back
    // to a common factor); one without misfit (noise-free data) goes to 0,
    // which ratio_point() floors. Keeping the input factor instead would
    // break the step's independence of the input's overall scale.
    if (!(r > 0)) ok = false;
    else next.theta[g] = s.theta[g] * std::max(num, 0.0) / r;
  }
  for (double t : next.theta) ok = ok && std::isfinite(t) && t >= 0;
  return next;
}

/// The floor as a bound on the log ratio: h(x) ≥ 0 at kXMin and ≤ 0 at
/// kXMax, because the floor clamps the step's output there.
const double kXMax = -std::log(kFloor), kXMin = -kXMax;

/// One evaluation of h at the log ratio x: the step's output scale (with
/// the floor) and the groups' redundancies.
struct RatioPoint {
  double x = 0, h = 0;
  NoiseScale next;
  std::array<double, kNoiseGroups> red{0, 0};
};

bool ratio_point(const Design& d, double x, RatioPoint& p) {
  NoiseScale s;
  s.theta = {std::exp(0.5 * x), std::exp(-0.5 * x)};
  bool ok = true;
  p.x = x;
  p.next = vce_step(d, s, p.red, ok);
  if (!ok) return false;
  const double top = std::max(p.next.theta[0], p.next.theta[1]);
  for (double& t : p.next.theta) t = std::max(t, kFloor * top);
  p.h = std::log(p.next.theta[0] / p.next.theta[1]) - x;
  return std::isfinite(p.h);
}

/// The root of h from the start `s` (the last scale: a few evaluations once
/// the rounds settle). Secant steps from the last two points; a step that
/// leaves the bracket is replaced by bisection (the domain's edges count as
/// bracket ends without being evaluated: the floor fixes the sign of h
/// there). Converged when |h| < 1e-10, or the bracket is narrower than
/// that; false (no estimate) without convergence in 100 evaluations. `s`
/// becomes the step's output at the root, which carries the overall scale.
bool solve_ratio(const Design& d, NoiseScale& s, std::array<double, kNoiseGroups>& red) {
  constexpr double kTol = 1e-10;
  constexpr int kMaxEvaluations = 100;
  double lo = kXMin, hi = kXMax;
  RatioPoint prev, cur;
  const double x0 = std::clamp(std::log(s.theta[0] / s.theta[1]), kXMin, kXMax);
  if (!ratio_point(d, x0, cur)) return false;
  bool have_prev = false;
  // An edge is evaluated only while it bounds the bracket; when its h has
  // the sign of a root beyond it (the floor, to rounding), the bracket
  // closes on it at the next test.
  for (int steps = 0;; ++steps) {
    if (std::abs(cur.h) < kTol) break;
    (cur.h > 0 ? lo : hi) = cur.x;
    if (hi - lo < kTol) break;
    if (steps == kMaxEvaluations) return false;  // the caller falls back to a common factor
    // The first move is the Förstner step itself.
    double x = cur.x + cur.h;
    if (have_prev && cur.h != prev.h) x = cur.x - cur.h * (cur.x - prev.x) / (cur.h - prev.h);
    if (!(x > lo && x < hi)) {
      // The edges themselves are legitimate roots (a group at the floor).
      if (x <= lo && lo == kXMin) {
        x = kXMin;
      } else if (x >= hi && hi == kXMax) {
        x = kXMax;
      } else {
        x = 0.5 * (lo + hi);
      }
    }
    RatioPoint next;
    if (!ratio_point(d, x, next)) return false;
    prev = cur;
    cur = next;
    have_prev = true;
  }
  s = cur.next;
  clamp(s);
  red = cur.red;
  return std::all_of(s.theta.begin(), s.theta.end(),
                     [](double t) { return std::isfinite(t) && t > 0; });
}

/// Σ tr Q_g over the inliers of `f`, each group.
std::array<double, kNoiseGroups> group_variances(const ObsList& obs, const Fit& f) {
  struct Sum {
    std::array<double, kNoiseGroups> t{0.0, 0.0};
    Sum& operator+=(const Sum& o) {
      for (int g = 0; g < kNoiseGroups; ++g) t[g] += o.t[g];
      return *this;
    }
  };
  return reduce_chunks(obs.size(), Sum{}, [&](std::size_t b, std::size_t e, Sum& acc) {
           for (std::size_t k = b; k < e; ++k)
             if (f.inlier[k])
               for (int g = 0; g < kNoiseGroups; ++g) acc.t[g] += obs[k].Q(g).trace();
         }).t;
}

/// The common factor: χ²/dof of the inliers of `f` at the scale `s`.
NoiseScale common_factor(const ObsList& obs, const Fit& f, const NoiseScale& s, int u) {
  double chi2 = 0;
  std::size_t n = 0;
  const Mat3 R = f.p.R();
  for (std::size_t k = 0; k < obs.size(); ++k)
    if (f.inlier[k]) chi2 += normalized2(obs[k], R, f.p.terms), ++n;
  const double dof = 2.0 * static_cast<double>(n) - u;
  NoiseScale out = s;
  if (dof > 0 && chi2 > 0) out.scale_by(chi2 / dof);
  clamp(out);
  return out;
}

}  // namespace

NoiseScale median_scale(const ObsList& obs, const Params& p, NoiseScale s) {
  std::vector<double> d2 = normalized2_all(obs, p.R(), p.terms);
  auto mid = d2.begin() + static_cast<std::ptrdiff_t>(d2.size() / 2);
  std::nth_element(d2.begin(), mid, d2.end());
  const double f = *mid / (2.0 * std::log(2.0));
  if (f > 0 && std::isfinite(f))  // an exact fit (noise-free data) keeps the given scale
    s.scale_by(f);
  clamp(s);
  return s;
}

namespace {

/// The positions' share of the redundancy needed to give them a factor.
constexpr double kMinPositionRedundancy = 5.0;
/// The likelihood-ratio statistic (χ²₁ under the given ratio) above which
/// the positions get their own factor: p = 0.001, so that a noise model
/// whose position figure is right keeps today's two groups all but once in
/// a thousand campaigns.
constexpr double kPositionLr = 10.83;

/// The restricted (REML) log-likelihood of the design's residuals, but for
/// a constant, at the components' factors (ta, tb): in the basis of
/// design_of() λ_i = ta e_i + tb (1 − e_i) and
/// −2ℓ_R = Σ_i (log λ_i + c_i²/λ_i) + log det N, N = Σ_i b_i b_iᵀ/λ_i.
/// The residuals are those at the fit's parameters for either factors.
double reml_loglik(const Design& d, double ta, double tb) {
  const int u = d.u;
  struct Sum {
    Eigen::MatrixXd N;
    double s = 0;
    Sum& operator+=(const Sum& o) {
      N += o.N;
      s += o.s;
      return *this;
    }
  };
  Sum sum = reduce_chunks(d.n, Sum{Eigen::MatrixXd::Zero(u, u), 0.0},
                          [&](std::size_t b, std::size_t e, Sum& acc) {
    for (std::size_t j = b; j < e; ++j) {
      const float* B = d.b(j);
      const double* c = d.c(j);
      for (int i = 0; i < 2; ++i) {
        const double lambda = ta * c[2 + i] + tb * (1.0 - c[2 + i]);
        acc.s += std::log(lambda) + c[i] * c[i] / lambda;
        for (int col = 0; col < u; ++col)
          for (int row = col; row < u; ++row)
            acc.N(row, col) += double(B[2 * row + i]) * double(B[2 * col + i]) / lambda;
      }
    }
  });
  symmetrize_lower(sum.N);
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(sum.N);
  if (ldlt.info() != Eigen::Success || !ldlt.isPositive()) return -HUGE_VAL;
  return -0.5 * (sum.s + ldlt.vectorD().array().log().sum());
}

/// The positions apart from the rest of the noise (NoiseScale::position):
/// `e.scale` fixes the rest's ratios; the design of the fit's `n` inliers
/// then separates the positions' share (vehicle GNSS and target survey,
/// ∝ 1/range) from everything else, which their range dependence allows,
/// by the same fixed point. The split needs kMinPositionRedundancy in the
/// positions and, with `test`, a restricted likelihood that rejects the
/// given ratio (kPositionLr); `e.positions.note` says which. Returns
/// whether `e.scale` was changed.
bool positions_apart(const ObsList& obs, const Fit& f, std::size_t n, NoiseEstimate& e,
                     bool test) {
  const NoiseScale at = e.scale;
  const double rows = 2.0 * static_cast<double>(n), u = f.fitted.count();
  // As much redundancy as the two groups need to be told apart (each
  // kMinGroupRedundancy): on less, the likelihood ratio of a factor at its
  // floor is far from χ²₁ (12 sightings of the bundled campaign give 13 for
  // positions whose figure is right).
  if (!(rows - u >= 2 * kMinGroupRedundancy)) {
    e.positions.note = fmt::format(
        "not told apart from the rest of the line of sight: redundancy {:.0f}, {:.0f} needed",
        rows - u, 2 * kMinGroupRedundancy);
    return false;
  }
  const Design d = design_of(obs, f, position_share, at);
  NoiseScale s;
  std::array<double, kNoiseGroups> red{0, 0};
  if (!solve_ratio(d, s, red)) {
    e.positions.note =
        "not told apart from the rest of the line of sight: their factor has no estimate";
    return false;
  }
  if (!(red[1] >= kMinPositionRedundancy)) {
    e.positions.note = fmt::format(
        "not told apart from the rest of the line of sight: they carry {:.1f} of the redundancy, "
        "{:.0f} needed",
        red[1], kMinPositionRedundancy);
    return false;
  }
  if (test) {
    double vpv = 0;  // the common factor's REML estimate, at unit factors
    for (std::size_t j = 0; j < d.n; ++j) vpv += d.c(j)[0] * d.c(j)[0] + d.c(j)[1] * d.c(j)[1];
    const double common = vpv / (rows - u);
    const double l1 = reml_loglik(d, s.theta[0], s.theta[1]), l0 = reml_loglik(d, common, common);
    const double lr = std::isfinite(l1) && std::isfinite(l0) ? 2.0 * (l1 - l0) : 0.0;
    e.positions.likelihood_ratio = std::max(lr, 0.0);
    if (!(lr > kPositionLr)) {
      e.positions.note = fmt::format(
          "kept with the line of sight: the data agree with the given ratio (likelihood ratio "
          "{:.1f}, apart above {:.2f})",
          e.positions.likelihood_ratio, kPositionLr);
      return false;
    }
    e.positions.note = fmt::format(
        "apart from the rest of the line of sight: the data reject the given ratio (likelihood "
        "ratio {:.1f} > {:.2f})",
        lr, kPositionLr);
  }
  e.scale.theta = {at.theta[kInsGroup] * s.theta[0], at.theta[kLosGroup] * s.theta[0]};
  e.scale.position = at.theta[kLosGroup] * s.theta[1];
  clamp(e.scale);
  e.positions.factor = e.scale.position;
  e.positions.redundancy = red[1];
  return true;
}

bool has_position_noise(const ObsList& obs, const Fit& f) {
  for (std::size_t k = 0; k < obs.size(); ++k)
    if (f.inlier[k] && obs[k].Qp().trace() > 0) return true;
  return false;
}

/// The two groups' factors (INS attitude; line of sight) at the positions'
/// ratio `rho` to the rest of the line of sight (1: as given, inside it):
/// REML when each group carries kMinGroupRedundancy at the given ratios,
/// else one common factor. `e.scale` (its position factor rho θ_LOS, or
/// none at rho = 1) is the input scale; `e` gets the estimate.
void two_groups(FineProblem& prob, const Fit& f, double rho, NoiseEstimate& e) {
  const ObsList& obs = prob.sightings();
  NoiseScale base = e.scale;
  base.position = 0;
  const Design d = rho == 1.0 ? design_of(obs, f) : [&] {
    NoiseScale at;
    at.position = rho;
    return design_of(obs, f, groups_with_positions, at);
  }();
  const int u = d.u;
  const double redundancy = 2.0 * static_cast<double>(d.n) - u;
  // Groups that the noise model leaves empty are not estimated.
  const std::array<double, kNoiseGroups> var = group_variances(obs, f);
  bool ok = var[kInsGroup] > 0 && var[kLosGroup] > 0;
  NoiseScale s = base;
  std::array<double, kNoiseGroups> red{0, 0};
  // Separable groups: at the given ratios each must carry its share of the
  // redundancy. Later a group may legitimately shrink towards nil (a
  // perfect INS on a fixed mount), and its share with it.
  if (ok) {
    vce_step(d, NoiseScale{}, red, ok);
    ok = ok && red[kInsGroup] >= kMinGroupRedundancy && red[kLosGroup] >= kMinGroupRedundancy;
  }
  if (ok) ok = solve_ratio(d, s, red);
  if (ok) {
    e.scale = s;
    e.method = "variance components";
    e.redundancy = red;
  } else {
    if (rho != 1.0) base.position = rho * base.theta[kLosGroup];
    prob.rescale(base);  // χ² at the input scale and f.p
    e.scale = common_factor(obs, f, base, u);
    e.method = "common factor";
    e.redundancy = {redundancy, redundancy};
  }
  if (rho != 1.0) e.scale.position = rho * e.scale.theta[kLosGroup];
}

}  // namespace

NoiseEstimate estimate_noise(FineProblem& prob, const Fit& f) {
  prob.set_covariances(f.p);
  const ObsList& obs = prob.sightings();
  NoiseEstimate e;
  e.scale = f.scale;
  const std::size_t n = static_cast<std::size_t>(
      std::count(f.inlier.begin(), f.inlier.end(), true));
  const double redundancy = 2.0 * static_cast<double>(n) - f.fitted.count();
  if (n == 0 || redundancy < kMinRedundancy) {
    if (n > 0) e.method = "given (too little redundancy to estimate the noise)";
    e.positions = f.positions;  // the scale kept is the fit's, its positions' factor with it
    prob.rescale(e.scale);
    return e;
  }
  // The two groups as ever, positions inside the line of sight's at the
  // given ratio; with targets at a range, positions_apart() then tests the
  // given ratio of the positions to the rest. When the data reject it, the
  // two groups' estimate carried the positions' misfit: the positions are
  // held against everything else at the fit's own ratios instead, and the
  // two groups (with the positions' factor held) and the positions (with
  // theirs) are re-estimated in turn, to the joint fixed point of the
  // three components' REML.
  e.scale.position = 0;
  two_groups(prob, f, 1.0, e);
  if (has_position_noise(obs, f) && positions_apart(obs, f, n, e, true)) {
    const PositionNoise decided = e.positions;
    // Each round is two passes over the inliers' design. On many sightings
    // the robust rounds, which start from the last scale, carry it on
    // instead: there the early rounds, before the selection has found the
    // terms, split the positions off for the terms' misfit (10⁶ sightings
    // of the bundled campaign: 8 of 12 estimates, none at the end), and
    // the restart would double the fit's time.
    constexpr std::size_t kManyInliers = 20000;
    NoiseEstimate g = e;
    g.scale = f.scale;
    g.scale.position = 0;
    if (n <= kManyInliers && positions_apart(obs, f, n, g, false)) {
      constexpr int kMaxAlternations = 20;
      constexpr double kSettled = 1e-6;  // relative change of every factor
      for (int k = 0; k < kMaxAlternations; ++k) {
        const NoiseScale before = g.scale;
        two_groups(prob, f, g.scale.position / g.scale.theta[kLosGroup], g);
        const NoiseScale at_groups = g.scale;
        if (!positions_apart(obs, f, n, g, false)) {
          g.scale = at_groups;  // the positions' share no longer separates: the last stands
          break;
        }
        const auto moved = [](double x, double y) { return std::abs(x / y - 1.0) > kSettled; };
        if (!moved(g.scale.theta[0], before.theta[0]) &&
            !moved(g.scale.theta[1], before.theta[1]) && !moved(g.scale.position, before.position))
          break;
      }
      e = g;
    }
    const double redundancy_apart = e.positions.redundancy;
    e.positions = decided;
    e.positions.factor = e.scale.position;
    e.positions.redundancy = redundancy_apart;
    e.method += ", positions apart";
  }
  prob.rescale(e.scale);
  return e;
}

}  // namespace tcal::fine_detail
