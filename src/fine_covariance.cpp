// Uncertainty of the fine calibration: the parameter blocks' covariance,
// eq. 3's angles, and the pointing error the calibration's own uncertainty
// causes (fine_problem.hpp). Derivatives by automatic differentiation.
#include <ceres/jet.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include "fine_fit.hpp"
#include "tcal/angle.hpp"
#include "tcal/rotation.hpp"

namespace tcal::fine_detail {
namespace {

/// ∂(α, β, γ)/∂δ of eq. 3's angles of T_i_t with respect to the manifold
/// tangent δ of the quaternion (q' = [cos|δ|, sin|δ| δ/|δ|] ⊗ q, whose first
/// order is [1, δ] ⊗ q).
Eigen::Matrix3d euler_jacobian(const Params& p) {
  using Jet = ceres::Jet<double, 3>;
  const Eigen::Quaternion<Jet> d(Jet(1.0), Jet(0.0, 0), Jet(0.0, 1), Jet(0.0, 2));
  const Eigen::Quaternion<Jet> q(Jet(p.q[3]), Jet(p.q[0]), Jet(p.q[1]), Jet(p.q[2]));
  const Eigen::Matrix<Jet, 3, 3> R = (d * q).toRotationMatrix();
  const Eigen::Matrix<Jet, 3, 1> e = matrix_to_euler_t(R);
  Eigen::Matrix3d J;
  for (int r = 0; r < 3; ++r) J.row(r) = e[r].v.transpose();
  return J;
}

/// RMS over the used sightings of the 1σ pointing error that the
/// covariance `cov` of the parameters `fitted` causes (trace of J C Jᵀ in
/// the tangent plane).
double predicted_pointing_sigma_rad(const ObsList& obs, const Fit& f, const FreeSet& fitted,
                                    const Eigen::MatrixXd& cov) {
  struct Sum {
    double acc = 0;
    std::size_t cnt = 0;
    Sum& operator+=(const Sum& o) {
      acc += o.acc;
      cnt += o.cnt;
      return *this;
    }
  };
  const Mat3 R = f.p.R();
  const Sum s = reduce_chunks(obs.size(), Sum{}, [&](std::size_t b, std::size_t e, Sum& sum) {
    Eigen::Vector2d r;
    JacobianRows J;
    for (std::size_t k = b; k < e; ++k) {
      if (!f.inlier[k]) continue;
      residual_and_jacobian(obs[k], f.p, R, fitted, r, J);
      sum.acc += (J * cov * J.transpose()).trace();
      ++sum.cnt;
    }
  });
  return s.cnt ? std::sqrt(s.acc / s.cnt) : 0.0;
}

/// Autocorrelation of the 2-vector sequence `r` at lags 1…, up to (and
/// without) the first lag where it is no longer positive; empty when lag 1
/// is not significant.
std::vector<double> positive_autocorrelation(const std::vector<Eigen::Vector2d>& r) {
  const std::size_t n = r.size();
  std::vector<double> rho;
  if (n < 30) return rho;
  double c0 = 0;
  for (const auto& x : r) c0 += x.squaredNorm();
  if (!(c0 > 0)) return rho;
  // Each lag averages 2(n − l) products of unit variance: a lag-1 value of
  // 3/√(2n) is three of its standard errors.
  const double bar = 3.0 / std::sqrt(2.0 * static_cast<double>(n));
  for (std::size_t l = 1; l < n / 4; ++l) {
    double c = 0;
    for (std::size_t k = 0; k + l < n; ++k) c += r[k].dot(r[k + l]);
    const double v = c / c0;
    if (v <= (l == 1 ? bar : 0.0)) break;
    rho.push_back(v);
  }
  return rho;
}

}  // namespace

void account_for_serial_correlation(const ObsList& obs, Fit& f) {
  f.correlation_time = 1.0;
  f.correlation_lags = 0;
  if (!f.cov_ok) return;
  // Only a track's order is an order in time: sightings from stops, or from
  // a telescope's run across the sky, follow one another in whatever order.
  for (std::size_t k = 0; k < obs.size(); ++k)
    if (!obs[k].has_time || (k > 0 && obs[k].time_utc_ns < obs[k - 1].time_utc_ns))
      return;
  std::vector<std::size_t> idx = indices_of(f.inlier);
  std::vector<Eigen::Vector2d> r;
  r.reserve(idx.size());
  const Mat3 R = f.p.R();
  for (std::size_t k : idx) r.push_back(obs[k].W() * residual_of(obs[k], R, f.p.terms));
  const std::vector<double> rho = positive_autocorrelation(r);
  if (rho.empty()) return;
  const int u = f.fitted.count();
  const std::size_t L = rho.size();
  // M = Σ_k A_kᵀA_k + Σ_l ρ_l (S_l + S_lᵀ), S_l = Σ_k A_kᵀA_{k+l}, in one
  // pass: each chunk evaluates the L whitened Jacobians before its start
  // again, so nothing per sighting is kept.
  struct Lagged {
    Eigen::MatrixXd M;
    Lagged& operator+=(const Lagged& o) {
      M += o.M;
      return *this;
    }
  };
  const Lagged zero{Eigen::MatrixXd::Zero(u, u)};
  const Lagged sum = reduce_chunks(idx.size(), zero, [&](std::size_t b, std::size_t e,
                                                         Lagged& acc) {
    const std::size_t first = b >= L ? b - L : 0;
    std::vector<JacobianRows> A(e - first);
    Eigen::Vector2d r;
    for (std::size_t j = first; j < e; ++j) {
      const Obs& o = obs[idx[j]];
      residual_and_jacobian(o, f.p, R, f.fitted, r, A[j - first]);
      A[j - first] = o.W() * A[j - first];
    }
    Eigen::MatrixXd S = Eigen::MatrixXd::Zero(u, u);
    for (std::size_t j = b; j < e; ++j) {
      const JacobianRows& a = A[j - first];
      acc.M.noalias() += a.transpose() * a;
      for (std::size_t l = 1; l <= L && l <= j; ++l) {
        // The pair (j − l, j): S_l gains A_{j−l}ᵀ A_j.
        if (j - l < first) break;
        S.noalias() = A[j - l - first].transpose() * a;
        acc.M += rho[l - 1] * (S + S.transpose());
      }
    }
  });
  // The priors' information belongs in the middle too: C (M + P) C, which
  // is C where the residuals are uncorrelated (M = H) and never wider than
  // a prior.
  NormalEquations mp{sum.M, Eigen::VectorXd::Zero(sum.M.rows()), 0.0};
  add_prior(mp, f.p, f.fitted, f.prior);
  const Eigen::MatrixXd& M = mp.H;
  f.cov = f.cov * M * f.cov;
  f.cov = 0.5 * (f.cov + f.cov.transpose());
  f.correlation_lags = static_cast<int>(rho.size());
  f.correlation_time = 1.0;
  for (double v : rho) f.correlation_time += 2.0 * v;
}

bool account_for_absorbed_terms(const ObsList& obs, Fit& f) {
  if (!f.cov_ok || f.absorbed == TermMask{}) return false;
  // The absorbed terms free, each under its tolerance, centred on the value
  // the fit held it at (its seed).
  FreeSet aug = f.fitted;
  TermPrior with_tol = f.prior;
  for (int t = 0; t < kMountTermCount; ++t) {
    if (!f.absorbed[t] || f.fitted.terms[t]) continue;
    aug.terms[t] = true;
    if (!(with_tol.sigma[t] > 0)) with_tol.sigma[t] = deg_to_rad(kTermToleranceDeg);
    with_tol.mean[t] = f.p.terms[t];
  }
  if (aug == f.fitted) return false;
  // Places in aug's FreeSet order (rotation, terms in table order, latency,
  // lever arm) of the fitted parameters and of the absorbed terms.
  std::vector<int> fit_at, abs_at;
  for (int c = 0; c < 3; ++c) fit_at.push_back(c);
  int k = 3;
  for (int t = 0; t < kMountTermCount; ++t) {
    if (!aug.terms[t]) continue;
    (f.fitted.terms[t] ? fit_at : abs_at).push_back(k++);
  }
  for (int c = 0; c < (aug.latency ? 1 : 0) + (aug.lever_arm ? 3 : 0); ++c) fit_at.push_back(k++);
  // The fit held each absorbed term at its seed. Had it been off by δa, the
  // fitted parameters would have moved by A δa, A = −H_ff⁻¹ H_fa (the alias
  // matrix): their error is the data's plus A δa. What δa is, the data and
  // the term's tolerance say together: with the terms free under it, one
  // Gauss–Newton step from the fit gives their posterior mean â and
  // covariance S, and E[δa δaᵀ] = S + â âᵀ (a term the data see as small
  // adds little; one they cannot see adds its tolerance).
  NormalEquations ne = normal_equations(obs, f.inlier, f.p, aug, false);
  add_prior(ne, f.p, aug, with_tol);
  const Eigen::MatrixXd C_aug = covariance_from_information(ne.H);
  if (C_aug.size() == 0) return false;
  const Eigen::VectorXd step = -C_aug * ne.g;
  const int n = f.fitted.count(), m = static_cast<int>(abs_at.size());
  Eigen::MatrixXd Hff(n, n), Hfa(n, m), T(m, m);
  Eigen::VectorXd a_hat(m);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) Hff(i, j) = ne.H(fit_at[i], fit_at[j]);
    for (int j = 0; j < m; ++j) Hfa(i, j) = ne.H(fit_at[i], abs_at[j]);
  }
  for (int i = 0; i < m; ++i) {
    a_hat[i] = step[abs_at[i]];
    for (int j = 0; j < m; ++j) T(i, j) = C_aug(abs_at[i], abs_at[j]);
  }
  T += a_hat * a_hat.transpose();
  // H_ff holds the fitted terms' own priors (as the fit had them), not the
  // absorbed terms' tolerance.
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(Hff);
  if (ldlt.info() != Eigen::Success) return false;
  const Eigen::MatrixXd A = -ldlt.solve(Hfa);
  if (!A.allFinite() || !T.allFinite()) return false;
  const Eigen::MatrixXd AT = A * T;
  f.cov += AT * A.transpose();
  f.cov = 0.5 * (f.cov + f.cov.transpose());
  // The fitted parameters and the absorbed terms together, for the pointing:
  // where the sightings are, J_f A + J_a ≈ 0 and the two compensate.
  f.pointing_set = aug;
  f.pointing_cov = Eigen::MatrixXd::Zero(n + m, n + m);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) f.pointing_cov(fit_at[i], fit_at[j]) = f.cov(i, j);
    for (int j = 0; j < m; ++j)
      f.pointing_cov(fit_at[i], abs_at[j]) = f.pointing_cov(abs_at[j], fit_at[i]) = AT(i, j);
  }
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) f.pointing_cov(abs_at[i], abs_at[j]) = T(i, j);
  return true;
}

void fill_uncertainty(FineResult& out, const ObsList& obs, const Fit& f) {
  // The time block is reported when the sightings have rates (it was
  // estimated or could not be), the lever arm when it is not zero.
  const bool rates = has_rates(obs);
  const bool lever = f.p.lever_i_m != std::array<double, 3>{0, 0, 0};
  out.parameters = parameter_set(f.p, f.fitted, f.cov_ok ? f.cov : Eigen::MatrixXd(),
                                 rates || f.p.latency_s != 0.0, lever);
  if (!f.cov_ok) {
    out.warnings.push_back("covariance could not be computed (rank-deficient geometry)");
    return;
  }
  const Eigen::Matrix3d Je = euler_jacobian(f.p);
  out.angles_covariance = Je * f.cov.topLeftCorner(3, 3) * Je.transpose();
  // The domain of the prediction: the used sightings' encoder angles.
  std::vector<double> az;
  double el_lo = 90, el_hi = -90;
  for (std::size_t k = 0; k < obs.size(); ++k) {
    if (!f.inlier[k]) continue;
    el_lo = std::min(el_lo, rad_to_deg(obs[k].el));
    el_hi = std::max(el_hi, rad_to_deg(obs[k].el));
    az.push_back(wrap_0_360_deg(rad_to_deg(obs[k].az)));
  }
  if (!az.empty()) {
    out.pointing_elevations_deg = {el_lo, el_hi};
    std::sort(az.begin(), az.end());
    // The arc they cover is the circle less its largest empty gap.
    double gap = az.front() + 360.0 - az.back();
    std::size_t after = 0;  // the first azimuth after the largest gap
    for (std::size_t k = 1; k < az.size(); ++k)
      if (az[k] - az[k - 1] > gap) gap = az[k] - az[k - 1], after = k;
    constexpr double kFullCircleGapDeg = 30.0;
    if (gap > kFullCircleGapDeg)
      out.pointing_azimuths_deg = {az[after], az[after == 0 ? az.size() - 1 : after - 1]};
  }
  const bool absorbed = f.pointing_cov.size() > 0;
  out.predicted_pointing_sigma_deg = rad_to_deg(predicted_pointing_sigma_rad(
      obs, f, absorbed ? f.pointing_set : f.fitted, absorbed ? f.pointing_cov : f.cov));
}

}  // namespace tcal::fine_detail

namespace tcal {

Eigen::Matrix3d FineResult::rotation_covariance() const {
  return deg_to_rad(1.0) * deg_to_rad(1.0) *
         parameters.covariance_of({"rot_x", "rot_y", "rot_z"});
}

double FineResult::term_sigma_rad(MountTerm t) const {
  const Parameter* p = parameters.find(mount_term_name(t));
  return p && p->fitted ? deg_to_rad(p->sigma) : 0.0;
}

}  // namespace tcal
