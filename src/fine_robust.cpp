// Robust fitting for the fine calibration: the consensus start, the rounds
// of Cauchy-loss fitting and χ² exclusion (fine_problem.hpp).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <random>

#include "fine_problem.hpp"
#include "tcal/angle.hpp"

namespace tcal::fine_detail {
namespace {

/// Start of the robust fit: the pair of sightings whose two-direction SVD
/// rotation explains the most sightings (all pairs up to 60 sightings, else
/// 400 seeded random pairs; each candidate scored on at most 2000 sightings
/// spread evenly over the data, which keeps the start O(N)).
Params consensus_start(const std::vector<Obs>& obs, const Params& seed, double chi2_cut,
                       unsigned rng_seed) {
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
  Params best = seed;
  std::size_t best_count = 0;
  double best_cost = INFINITY;
  for (const auto& [a, b] : pairs) {
    if (obs[a].u_i.cross(obs[b].u_i).norm() < deg_to_rad(1.0)) continue;  // too parallel
    bool ok = false;
    const Mat3 R = weighted_svd_rotation(obs, {a, b}, seed.terms, &ok);
    if (!ok) continue;
    std::size_t count = 0;
    double cost = 0;
    for (std::size_t k = 0; k < n; k += stride) {
      const double d2 = normalized2(obs[k], R, seed.terms);
      if (d2 < chi2_cut) ++count;
      cost += std::min(d2, chi2_cut);
    }
    if (count > best_count || (count == best_count && cost < best_cost)) {
      best = seed;
      best.set_R(R);
      best_count = count;
      best_cost = cost;
    }
  }
  return best;
}

std::size_t count_inliers(const std::vector<Obs>& obs, const Params& p, double cut) {
  const Mat3 R = p.R();
  std::size_t c = 0;
  for (const auto& o : obs) c += normalized2(o, R, p.terms) < cut;
  return c;
}

/// The plain start: weighted SVD over all, replaced by the consensus when
/// robust and the consensus explains more sightings.
Params cold_start(std::vector<Obs>& obs, const FineOptions& opt) {
  Params p;
  p.terms = opt.mount_seed.term_rad;
  update_whitening(obs, p, opt.noise);
  std::vector<std::size_t> all(obs.size());
  std::iota(all.begin(), all.end(), 0);
  p.set_R(weighted_svd_rotation(obs, all, p.terms));
  update_whitening(obs, p, opt.noise);
  if (opt.robust) {
    const Params cons = consensus_start(obs, p, opt.outlier_chi2, opt.seed);
    if (count_inliers(obs, cons, opt.outlier_chi2) > count_inliers(obs, p, opt.outlier_chi2))
      p = cons;
  }
  return p;
}

void add_iterations(SolverStatus& total, const SolverStatus& s) {
  total.iterations += s.iterations;
  total.converged = total.converged && s.converged;
  if (!s.message.empty()) total.message = s.message;
}

/// Rounds of fitting and exclusion until the inlier set settles.
void robust_rounds(std::vector<Obs>& obs, const FineOptions& opt, bool ml, Fit& f) {
  const std::size_t n = obs.size();
  for (int round = 0; round < 8; ++round) {
    update_whitening(obs, f.p, opt.noise);
    if (ml) {
      add_iterations(f.status, solve(obs, f.inlier, f.fitted, opt.robust && round == 0, f.p, nullptr));
    } else {
      f.p.set_R(weighted_svd_rotation(obs, indices_of(f.inlier), f.p.terms));
    }
    if (!opt.robust) break;
    std::vector<bool> next(n);
    std::size_t kept = 0;
    const Mat3 R = f.p.R();
    for (std::size_t k = 0; k < n; ++k)
      kept += next[k] = normalized2(obs[k], R, f.p.terms) < opt.outlier_chi2;
    if (kept < 2) break;  // the noise model is far too tight: keep everyone
    if (next == f.inlier && round > 0) break;
    f.inlier = next;
  }
}

}  // namespace

Fit run_fit(std::vector<Obs>& obs, const FineOptions& opt, const TermMask& fitted, bool ml,
            const Fit* warm) {
  const std::size_t n = obs.size();
  Fit f;
  f.fitted = fitted;
  // With `warm`, parameters only: the warm fit's inlier set was judged
  // without the candidate term, which makes good sightings look like
  // outliers; the Cauchy loss of the first round re-judges every sighting.
  f.p = warm ? warm->p : cold_start(obs, opt);
  f.inlier.assign(n, true);
  f.status = {true, 0, ""};
  robust_rounds(obs, opt, ml, f);
  SolverStatus total = f.status;
  if (!ml) total = {true, 0, "closed-form weighted SVD (no iterations)"};
  update_whitening(obs, f.p, opt.noise);
  const SolverStatus last = solve(obs, f.inlier, fitted, false, f.p, &f.cov, /*optimize=*/ml);
  if (ml) add_iterations(total, last);
  f.status = total;
  f.cov_ok = f.cov.size() > 0;
  f.chi2 = f.capped_chi2 = 0;
  const Mat3 R = f.p.R();
  for (std::size_t k = 0; k < n; ++k) {
    const double d2 = normalized2(obs[k], R, f.p.terms);
    if (f.inlier[k]) f.chi2 += d2;
    f.capped_chi2 += opt.robust ? std::min(d2, opt.outlier_chi2) : d2;
  }
  return f;
}

}  // namespace tcal::fine_detail
