// Automatic selection of mount terms for the fine calibration: forward
// selection by the Bayesian information criterion and significance.
#include <fmt/format.h>

#include <cmath>

#include "fine_problem.hpp"

namespace tcal::fine_detail {
namespace {

/// Offered to the selection: not yet fitted, and a basis that stays bounded
/// on these sightings (mount_model.hpp, kMaxTermBasis).
bool offered(const std::vector<Obs>& obs, const TermMask& fitted, int t) {
  return !fitted[t] && term_supported(obs, static_cast<MountTerm>(t));
}

struct Candidate {
  int term = -1;
  Fit fit;
  double bic = 0;
};

/// Tries each offered term on top of `f`; the best one that lowers the BIC
/// and is significant (|value − seed| > 3σ), if any.
Candidate best_addition(std::vector<Obs>& obs, const FineOptions& opt, const Fit& f,
                        double current_bic, double log_n, std::vector<std::string>& log) {
  Candidate best;
  best.bic = current_bic;
  for (int t = 0; t < kMountTermCount; ++t) {
    if (!offered(obs, f.fitted, t)) continue;
    TermMask trial = f.fitted;
    trial[t] = true;
    Fit x = run_fit(obs, opt, trial, true, &f);
    const double b = x.capped_chi2 + (3 + count_fitted(trial)) * log_n;
    const auto free = free_parameters(trial);
    int pos = 0;
    while (free[pos].name != mount_term_name(static_cast<MountTerm>(t))) ++pos;
    const double sigma = x.cov_ok ? std::sqrt(std::max(x.cov(pos, pos), 0.0)) : INFINITY;
    const double z = std::abs(x.p.terms[t] - opt.mount_seed.term_rad[t]) / sigma;
    log.push_back(fmt::format("+{}: chi2 {:.2f}, BIC {:.2f}, |value|/sigma {:.1f}",
                              mount_term_name(static_cast<MountTerm>(t)), x.capped_chi2, b, z));
    if (b < best.bic && z > 3.0) best = {t, std::move(x), b};
  }
  return best;
}

}  // namespace

bool term_supported(const std::vector<Obs>& obs, MountTerm t) {
  const MountTermDef& d = kMountTermTable[static_cast<int>(t)];
  if (d.basis == TermBasis::none) return true;
  for (const auto& o : obs)
    if (!(std::abs(mount_term_basis(d, o.az, o.el)) <= kMaxTermBasis)) return false;
  return true;
}

Fit select_terms(std::vector<Obs>& obs, const FineOptions& opt, Fit f,
                 std::vector<std::string>& log) {
  // The χ² is capped per sighting at the outlier cut and summed over all
  // sightings, so fits that exclude different sightings compare fairly
  // (unmodelled terms make good sightings look like outliers).
  const double log_n = std::log(2.0 * static_cast<double>(obs.size()));
  double bic = f.capped_chi2 + (3 + count_fitted(f.fitted)) * log_n;
  log.push_back(fmt::format("none: chi2 {:.2f}, BIC {:.2f}", f.capped_chi2, bic));
  while (true) {
    Candidate c = best_addition(obs, opt, f, bic, log_n, log);
    if (c.term < 0) break;
    f = std::move(c.fit);
    bic = c.bic;
  }
  return f;
}

}  // namespace tcal::fine_detail
