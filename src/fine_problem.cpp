// The fine calibration's problem: residuals, whitening under FineProblem's
// keys, normal equations and one solve (fine_problem.hpp).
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
  directions_.reset();
  const Vec3 L(p.lever_i_m[0], p.lever_i_m[1], p.lever_i_m[2]);
  for (auto& o : obs_)
    if (o.src) move_direction(o, p.latency_s, L);
  directions_ = key;
}

void FineProblem::whiten(const Params& p, const NoiseScale& scale) {
  const CovarianceKey key = covariance_key(p);
  if (covariances_ == key) return rescale(scale);
  // Unknown until the pass is through: a sighting that cannot be whitened
  // throws half-way, and the keys must not then claim the old state.
  covariances_.reset();
  whitening_.reset();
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
  covariances_.reset();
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
  whitening_.reset();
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

std::vector<std::size_t> indices_of(const std::vector<bool>& mask) {
  std::vector<std::size_t> idx;
  for (std::size_t k = 0; k < mask.size(); ++k)
    if (mask[k]) idx.push_back(k);
  return idx;
}

}  // namespace tcal::fine_detail
