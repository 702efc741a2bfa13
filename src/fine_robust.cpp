// Robust fitting for the fine calibration: the consensus start, the rounds
// of Cauchy-loss fitting and χ² exclusion (fine_problem.hpp).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "fine_fit.hpp"
#include "tcal/angle.hpp"

namespace tcal::fine_detail {
namespace {

/// Median of the normalised squared residuals over every `stride`-th sighting.
double median_d2(const ObsList& obs, const Mat3& R, const Terms& terms,
                 std::size_t stride, std::vector<double>& buf) {
  buf.clear();
  for (std::size_t k = 0; k < obs.size(); k += stride) buf.push_back(normalized2(obs[k], R, terms));
  auto mid = buf.begin() + static_cast<std::ptrdiff_t>(buf.size() / 2);
  std::nth_element(buf.begin(), mid, buf.end());
  return *mid;
}

/// Start of the robust fit: the pair of sightings whose two-direction SVD
/// rotation has the least median residual (least median of squares: it
/// needs no noise scale, and holds while more than half of the sightings
/// are good). All pairs up to 60 sightings, else 400 seeded random pairs;
/// each scored on at most 2000 sightings spread evenly over the data.
Params consensus_start(const ObsList& obs, const Params& seed, unsigned rng_seed) {
  const std::size_t n = obs.size();
  std::vector<std::pair<std::size_t, std::size_t>> pairs;
  if (n <= 60) {
    for (std::size_t a = 0; a < n; ++a)
      for (std::size_t b = a + 1; b < n; ++b) pairs.emplace_back(a, b);
  } else {
    std::mt19937_64 rng(rng_seed);
    std::uniform_int_distribution<std::size_t> pick(0, n - 1);
    for (int k = 0; k < 400; ++k) {
      const std::size_t a = pick(rng), b = pick(rng);
      if (a != b) pairs.emplace_back(a, b);
    }
  }
  constexpr std::size_t kScored = 2000;
  const std::size_t stride = std::max<std::size_t>(1, n / kScored);
  std::vector<double> buf;
  Params best = seed;
  double best_median = median_d2(obs, seed.R(), seed.terms, stride, buf);
  for (const auto& [a, b] : pairs) {
    if (obs[a].u_i.cross(obs[b].u_i).norm() < deg_to_rad(1.0)) continue;  // too parallel
    bool ok = false;
    const Mat3 R = weighted_svd_rotation(obs, {a, b}, seed.terms, &ok);
    if (!ok) continue;
    const double m = median_d2(obs, R, seed.terms, stride, buf);
    if (m < best_median) {
      best = seed;
      best.set_R(R);
      best_median = m;
    }
  }
  return best;
}

std::size_t count_inliers(const ObsList& obs, const Params& p, double cut) {
  std::size_t c = 0;
  for (double d2 : normalized2_all(obs, p.R(), p.terms)) c += d2 < cut;
  return c;
}

/// The start: weighted SVD over all, then (robust) the least-median
/// consensus, and with self-calibration the median-based noise scale.
Params cold_start(FineProblem& prob, const FineOptions& opt, Fit& f) {
  const ObsList& obs = prob.sightings();
  Params p = start_params(opt);
  prob.whiten(p, f.scale);
  std::vector<std::size_t> all(obs.size());
  std::iota(all.begin(), all.end(), 0);
  p.set_R(weighted_svd_rotation(obs, all, p.terms));
  prob.whiten(p, f.scale);
  if (opt.robust) p = consensus_start(obs, p, opt.seed);
  if (opt.robust && opt.estimate_noise) {
    f.scale = median_scale(obs, p, f.scale);
    prob.whiten(p, f.scale);
  }
  f.consensus = opt.robust ? count_inliers(obs, p, opt.outlier_chi2) : obs.size();
  return p;
}

void add_iterations(SolverStatus& total, const SolverStatus& s) {
  total.iterations += s.iterations;
  if (total.converged() && !s.converged()) total.termination = s.termination;
  if (!s.message.empty()) total.message = s.message;
}

/// Rounds of fitting, exclusion and (with `estimate`) noise estimation
/// until the inlier set and the scale settle.
void robust_rounds(FineProblem& prob, const FineOptions& opt, bool ml, bool estimate, Fit& f,
                   const Fit::FirstRound* first) {
  const std::size_t n = prob.size();
  for (int round = 0; round < 12; ++round) {
    std::vector<bool> next;
    if (round == 0 && first) {
      f.p = first->p;
      if (f.fitted.moves_direction()) prob.set_directions(f.p);  // as the solve leaves them
      next = first->kept;
      add_iterations(f.status, first->status);  // the fit's effort, reported alike
    } else {
      prob.whiten(f.p, f.scale);
      SolverStatus s{Termination::convergence, 0, ""};
      if (ml) {
        s = solve(prob, f.inlier, f.fitted, opt.robust && round == 0, f.p, nullptr, true, &f.prior);
        add_iterations(f.status, s);
      } else {
        f.p.set_R(weighted_svd_rotation(prob.sightings(), indices_of(f.inlier), f.p.terms));
      }
      // Exclusion at the current scale first, then the scale from the
      // sightings kept: estimated with the outliers in, it would swallow them.
      next = f.inlier;
      if (opt.robust) {
        std::size_t kept = 0;
        const std::vector<double> d2 = normalized2_all(prob.sightings(), f.p.R(), f.p.terms);
        for (std::size_t k = 0; k < n; ++k) kept += next[k] = d2[k] < opt.outlier_chi2;
        if (kept < 2) break;  // the noise model is far too tight: keep everyone
      }
      if (round == 0) f.first_round = Fit::FirstRound{f.p, next, s, f.scale};
    }
    bool scale_moved = false;
    if (estimate) {
      const NoiseScale before = f.scale;
      std::swap(f.inlier, next);
      const NoiseEstimate e = estimate_noise(prob, f);  // whitens at f.p and its scale
      std::swap(f.inlier, next);
      f.scale = e.scale;
      f.noise_method = e.method;
      f.noise_redundancy = e.redundancy;
      f.positions = e.positions;
      for (int g = 0; g < kNoiseGroups; ++g)
        scale_moved |= std::abs(std::log(f.scale.theta[g] / before.theta[g])) > 0.01;
      // The positions' factor appearing, going or moving.
      scale_moved |= (f.scale.position > 0) != (before.position > 0) ||
                     (f.scale.position > 0 &&
                      std::abs(std::log(f.scale.position / before.position)) > 0.01);
    }
    const bool settled = next == f.inlier && (round > 0 || !opt.robust) && !scale_moved;
    f.inlier = next;
    if (settled || (!opt.robust && !estimate)) break;
  }
}

}  // namespace

Fit run_fit(FineProblem& prob, const FineOptions& opt, const FreeSet& fitted, bool ml,
            const Fit* warm, bool estimate_scale, bool reuse_first_round) {
  const std::size_t n = prob.size();
  Fit f;
  f.fitted = fitted;
  f.prior = term_prior(opt);
  // With `warm`, parameters only: the warm fit's inlier set was judged
  // without the candidate term, which makes good sightings look like
  // outliers; the Cauchy loss of the first round re-judges every sighting.
  if (warm) {
    f.p = warm->p;
    f.scale = warm->scale;
    f.noise_method = warm->noise_method;
    f.noise_redundancy = warm->noise_redundancy;
    f.positions = warm->positions;
    f.consensus = warm->consensus;
  } else {
    f.p = cold_start(prob, opt, f);
  }
  f.inlier.assign(n, true);
  f.status = {Termination::convergence, 0, ""};
  const Fit::FirstRound* first = nullptr;
  if (reuse_first_round && warm && warm->first_round && warm->first_round->status.converged() &&
      warm->fitted == fitted && warm->first_round->scale == f.scale &&
      warm->prior.sigma == f.prior.sigma)
    first = &*warm->first_round;
  robust_rounds(prob, opt, ml, estimate_scale && opt.estimate_noise, f, first);
  SolverStatus total = f.status;
  if (!ml) total = {Termination::convergence, 0, "closed-form weighted SVD (no iterations)"};
  prob.whiten(f.p, f.scale);
  const SolverStatus last =
      solve(prob, f.inlier, fitted, false, f.p, &f.cov, /*optimize=*/ml, &f.prior);
  if (ml) add_iterations(total, last);
  f.status = total;
  f.cov_ok = f.cov.size() > 0;
  account_for_serial_correlation(prob.sightings(), f);
  f.chi2 = f.capped_chi2 = 0;
  const std::vector<double> d2 = normalized2_all(prob.sightings(), f.p.R(), f.p.terms);
  for (std::size_t k = 0; k < n; ++k) {
    if (f.inlier[k]) f.chi2 += d2[k];
    f.capped_chi2 += opt.robust ? std::min(d2[k], opt.outlier_chi2) : d2[k];
  }
  return f;
}

}  // namespace tcal::fine_detail
