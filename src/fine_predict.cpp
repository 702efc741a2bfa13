// Planning (plan.hpp, SPEC 5.4): the fine calibration's covariance predicted
// from the Fisher information of planned sightings, and the greedy choice of
// stops. Uses the fit's own residual, Jacobian and whitening
// (fine_problem.hpp), so the prediction weights a sighting exactly as the
// fit will.
#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "fine_fit.hpp"
#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/plan.hpp"

namespace tcal {
namespace {

using fine_detail::FreeSet;
using fine_detail::Obs;
using fine_detail::FineProblem;
using fine_detail::ObsList;
using fine_detail::Params;

/// The fit's linearisation point and the prepared sightings.
struct Linearised {
  Params p;
  FreeSet fitted;
  bool rates = false;
};

bool any_rates(const std::vector<Sighting>& s) {
  return std::any_of(s.begin(), s.end(), [](const Sighting& x) { return x.ins_rate_deg_s; });
}

Linearised linearise(const std::vector<Sighting>& planned, const Calibration& truth,
                     const PlanOptions& opt) {
  FineOptions fo;
  fo.mount_seed = truth.mount;
  fo.latency_s = truth.latency_s;
  fo.lever_arm_i_m = opt.lever_arm_i_m;
  Linearised l;
  l.p = fine_detail::start_params(fo);
  l.p.set_R(truth.T_i_t);
  l.rates = any_rates(planned);
  l.fitted.terms = opt.terms;
  l.fitted.latency = opt.latency && l.rates;
  return l;
}

/// The sightings `s` prepared and whitened at `p` under the given noise.
FineProblem prepared(const std::vector<Sighting>& s, const NoiseModel& nm, const Params& p,
                     const PlanOptions& opt, const char* what) {
  if (s.empty()) throw InputError(std::string("plan: no ") + what + " sightings");
  FineProblem prob(fine_detail::prepare(s, nm, p.latency_s, opt.lever_arm_i_m), nm);
  prob.whiten(p, fine_detail::NoiseScale{});
  return prob;
}

/// Whitened Jacobian A_k (2 × u) of each sighting.
std::vector<Eigen::MatrixXd> whitened_jacobians(const ObsList& obs, const Linearised& l) {
  std::vector<Eigen::MatrixXd> A;
  A.reserve(obs.size());
  for (const auto& o : obs) A.push_back(o.W() * fine_detail::residual_jacobian(o, l.p, l.fitted));
  return A;
}

/// Σ_k J_kᵀ J_k / n over the verification rows (unwhitened, radians): the
/// metric whose trace against a covariance is the mean pointing variance.
Eigen::MatrixXd verification_metric(const ObsList& ver, const Linearised& l,
                                    std::vector<Eigen::MatrixXd>* J_each = nullptr) {
  const int u = l.fitted.count();
  Eigen::MatrixXd M = Eigen::MatrixXd::Zero(u, u);
  for (const auto& o : ver) {
    const Eigen::MatrixXd J = fine_detail::residual_jacobian(o, l.p, l.fitted);
    M += J.transpose() * J;
    if (J_each) J_each->push_back(J);
  }
  return M / static_cast<double>(ver.size());
}

/// Directions in parameter space the information does not reach: the
/// eigenvectors of the information scaled to a unit diagonal whose
/// eigenvalue is below 1e-10 of the largest (a relative condition that
/// survives the units: rad and s differ by orders of magnitude).
std::vector<Eigen::VectorXd> null_directions(const Eigen::MatrixXd& F, Eigen::VectorXd& scale) {
  const int u = static_cast<int>(F.rows());
  scale.resize(u);
  for (int i = 0; i < u; ++i) scale[i] = F(i, i) > 0 ? 1.0 / std::sqrt(F(i, i)) : 0.0;
  std::vector<Eigen::VectorXd> out;
  for (int i = 0; i < u; ++i)
    if (scale[i] == 0.0) {
      Eigen::VectorXd e = Eigen::VectorXd::Zero(u);
      e[i] = 1.0;
      out.push_back(e);
    }
  if (!out.empty()) return out;
  const Eigen::MatrixXd Fs = scale.asDiagonal() * F * scale.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> es(Fs);
  const double top = es.eigenvalues().maxCoeff();
  for (int i = 0; i < u; ++i)
    if (!(es.eigenvalues()[i] > 1e-10 * top)) out.push_back(es.eigenvectors().col(i));
  return out;
}

/// The weak prior information of choose_stops(): (1 rad)⁻² or (1 s)⁻² per
/// parameter, internal units.
Eigen::MatrixXd weak_prior(int u) {
  return Eigen::MatrixXd::Identity(u, u);
}

}  // namespace

PlanPrediction predict_calibration(const std::vector<Sighting>& planned,
                                   const std::vector<Sighting>& verification,
                                   const Calibration& truth, const NoiseModel& noise,
                                   const PlanOptions& options) {
  const Linearised l = linearise(planned, truth, options);
  const FineProblem planned_problem = prepared(planned, noise, l.p, options, "planned");
  const FineProblem verification_problem =
      prepared(verification, noise, l.p, options, "verification");
  const ObsList& obs = planned_problem.sightings();
  const ObsList& ver = verification_problem.sightings();
  const int u = l.fitted.count();
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(u, u);
  for (const auto& a : whitened_jacobians(obs, l)) F += a.transpose() * a;

  PlanPrediction out;
  const std::vector<fine_detail::FreeParameter> names = fine_detail::free_parameters(l.fitted);
  for (int t = 0; t < kMountTermCount; ++t)
    if (l.fitted.terms[static_cast<std::size_t>(t)] &&
        !fine_detail::term_supported(obs, static_cast<MountTerm>(t)))
      out.warnings.push_back(fmt::format(
          "{}: its basis exceeds {} on some planned sightings; tcal fine would not fit it there",
          mount_term_name(static_cast<MountTerm>(t)), kMaxTermBasis));
  Eigen::VectorXd scale;
  const std::vector<Eigen::VectorXd> nulls = null_directions(F, scale);
  for (const auto& v : nulls) {
    std::string who;
    for (int i = 0; i < u; ++i)
      if (std::abs(v[i]) > 0.2)
        who += (who.empty() ? "" : ", ") + names[static_cast<std::size_t>(i)].name;
    out.warnings.push_back("rank deficient: the plan does not determine a combination of " + who);
  }
  out.determined = nulls.empty();
  Eigen::MatrixXd cov;
  if (out.determined) {
    // Inverse through the unit-diagonal scaling: the raw information mixes
    // rad⁻² and s⁻² and would lose digits.
    const Eigen::MatrixXd Fs = scale.asDiagonal() * F * scale.asDiagonal();
    cov =
        scale.asDiagonal() * Fs.ldlt().solve(Eigen::MatrixXd::Identity(u, u)) * scale.asDiagonal();
    cov = 0.5 * (cov + cov.transpose());
  }
  out.parameters = fine_detail::parameter_set(l.p, l.fitted, cov, l.rates, false);
  if (!out.determined) return out;
  out.correlation = out.parameters.correlation();
  const std::vector<std::string> fitted = out.parameters.fitted_names();
  for (int i = 0; i < u; ++i)
    for (int j = i + 1; j < u; ++j)
      if (std::abs(out.correlation(i, j)) > options.degenerate_correlation)
        out.warnings.push_back(
            fmt::format("{} and {} correlated {:+.3f}: the plan can hardly tell them apart",
                        fitted[static_cast<std::size_t>(i)], fitted[static_cast<std::size_t>(j)],
                        out.correlation(i, j)));
  std::vector<Eigen::MatrixXd> Jv;
  const Eigen::MatrixXd M = verification_metric(ver, l, &Jv);
  for (const auto& J : Jv)
    out.verification_sigma_deg.push_back(rad_to_deg(std::sqrt((J * cov * J.transpose()).trace())));
  out.predicted_pointing_sigma_deg = rad_to_deg(std::sqrt((M * cov).trace()));
  return out;
}

PlanChoice choose_stops(const std::vector<Sighting>& candidates,
                        const std::vector<Sighting>& verification, const Calibration& truth,
                        const NoiseModel& noise, const PlanOptions& options, std::size_t n) {
  if (n == 0 || n > candidates.size())
    throw InputError(fmt::format("--choose: {} stops from {} candidates", n, candidates.size()));
  const Linearised l = linearise(candidates, truth, options);
  const FineProblem candidate_problem = prepared(candidates, noise, l.p, options, "candidate");
  const FineProblem verification_problem =
      prepared(verification, noise, l.p, options, "verification");
  const ObsList& obs = candidate_problem.sightings();
  const ObsList& ver = verification_problem.sightings();
  const int u = l.fitted.count();
  const std::vector<Eigen::MatrixXd> A = whitened_jacobians(obs, l);
  const Eigen::MatrixXd M = verification_metric(ver, l);
  const Eigen::MatrixXd P = weak_prior(u);
  Eigen::MatrixXd F = Eigen::MatrixXd::Zero(u, u);
  std::vector<bool> used(candidates.size(), false);
  PlanChoice out;
  for (std::size_t step = 0; step < n; ++step) {
    double best = std::numeric_limits<double>::infinity();
    std::size_t pick = candidates.size();
    for (std::size_t k = 0; k < candidates.size(); ++k) {
      if (used[k]) continue;
      const Eigen::MatrixXd G = F + P + A[k].transpose() * A[k];
      const double v = (M * G.ldlt().solve(Eigen::MatrixXd::Identity(u, u))).trace();
      if (v < best) best = v, pick = k;
    }
    if (pick == candidates.size()) throw ModelError("plan: no candidate gives a finite criterion");
    used[pick] = true;
    F += A[pick].transpose() * A[pick];
    out.order.push_back(pick);
    Eigen::VectorXd scale;
    double fig = std::numeric_limits<double>::infinity();
    if (null_directions(F, scale).empty()) {
      const Eigen::MatrixXd Fs = scale.asDiagonal() * F * scale.asDiagonal();
      const Eigen::MatrixXd C = scale.asDiagonal() *
                                Fs.ldlt().solve(Eigen::MatrixXd::Identity(u, u)) *
                                scale.asDiagonal();
      fig = rad_to_deg(std::sqrt(std::max(0.0, (M * C).trace())));
    }
    out.predicted_after_each_stop_deg.push_back(fig);
  }
  return out;
}

std::array<bool, kMountTermCount> physical_terms_supported(const std::vector<Sighting>& planned,
                                                           const NoiseModel& noise) {
  const ObsList obs = fine_detail::prepare(planned, noise);
  std::array<bool, kMountTermCount> out{};
  for (int t = 0; t < kMountTermCount; ++t) {
    const MountTermDef& d = kMountTermTable[static_cast<std::size_t>(t)];
    if (d.family != TermFamily::physical) continue;
    if (fine_detail::term_supported(obs, static_cast<MountTerm>(t)))
      out[static_cast<std::size_t>(t)] = true;
  }
  return out;
}

}  // namespace tcal
