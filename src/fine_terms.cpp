// Automatic selection of mount terms for the fine calibration: forward
// selection by the Bayesian information criterion and significance.
#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <string_view>
#include <tuple>

#include "fine_fit.hpp"
#include "tcal/error.hpp"

namespace tcal::fine_detail {
namespace {

/// Offered to the selection: not yet fitted, and a basis that stays bounded
/// on these sightings (`supported`: term_supported(), found once, since each
/// scan evaluates the basis at every sighting).
bool offered(const TermMask& supported, const TermMask& fitted, int t, TermFamily family) {
  const MountTermDef& d = kMountTermTable[t];
  if (fitted[t] || d.family != family) return false;
  return supported[t];
}

/// |value|/σ a term must reach: 3σ for one test, raised for the number of
/// candidates of its family tested at each step (Bonferroni: the chance
/// that any of m null terms passes stays that of one 3σ test, 0.27 %).
double significance_bar(TermFamily family) {
  int m = 0;
  for (const auto& d : kMountTermTable) m += d.family == family;
  const double p = 0.0026997960632601866 / std::max(m, 1);  // two-sided, per candidate
  // Two-sided normal quantile by bisection on erfc (p ≥ 1e-6 here).
  double lo = 0, hi = 10;
  for (int k = 0; k < 100; ++k) {
    const double mid = (lo + hi) / 2;
    (std::erfc(mid / std::sqrt(2.0)) > p ? lo : hi) = mid;
  }
  return std::max(3.0, lo);
}

struct Candidate {
  int term = -1;
  Fit fit;
  double bic = 0;
};

/// Largest |correlation| of the fitted parameter at `pos` with any other
/// fitted parameter of `x`, and that parameter's name.
std::pair<double, std::string> worst_correlation(const Fit& x, int pos) {
  const auto free = free_parameters(x.fitted);
  double worst = 0;
  std::string with;
  for (int j = 0; j < x.cov.rows(); ++j) {
    if (j == pos) continue;
    const double d = std::sqrt(x.cov(pos, pos) * x.cov(j, j));
    const double c = d > 0 ? std::abs(x.cov(pos, j)) / d : 0.0;
    if (c > worst) worst = c, with = free[j].name;
  }
  return {worst, with};
}

/// A term the other parameters reproduce to this multiple correlation
/// (variance inflation 5·10³) is a twin of them, not a look-alike.
constexpr double kTwin = 0.9999;
/// Two parameters this correlated cannot be told apart by the data.
constexpr double kDegenerate = 0.995;
/// A harmonic (an empirical term) whose shape the parameters already fitted
/// explain to this multiple correlation (variance inflation 1/(1 − R²) > 25)
/// is not added: it would trade the physical terms' values for its own
/// rather than describe something they leave (on the MMT run, HESE against
/// IE and TF: R = 0.998, and IE would move by 20″).
constexpr double kShadowed = 0.98;

/// Multiple correlation of parameter `pos` with all the others, from the
/// covariance: R² = 1 − 1/(C_jj (C⁻¹)_jj).
double multiple_correlation(const Eigen::MatrixXd& C, int pos) {
  const Eigen::MatrixXd N = C.ldlt().solve(Eigen::MatrixXd::Identity(C.rows(), C.cols()));
  const double vif = C(pos, pos) * N(pos, pos);
  return vif > 1.0 ? std::sqrt(1.0 - 1.0 / vif) : 0.0;
}
/// A later term of the table must beat an earlier one by this much BIC to
/// be preferred (the table lists the physically expected terms first: IE
/// before TF, which look alike near the horizon).
constexpr double kPreferEarlier = 2.0;

/// BIC of a fit with k fitted parameters over n_obs numbers. With the noise
/// scale estimated, the scale is a parameter too and the criterion is the
/// profile likelihood's, n ln χ² + k ln n (a common factor of the weights
/// drops out); with the noise as given, χ² + k ln n.
double bic_of(const Fit& x, const FineOptions& opt, double n_obs) {
  const double k = x.fitted.count();
  const double fit_term = opt.estimate_noise ? n_obs * std::log(std::max(x.capped_chi2, 1e-300))
                                             : x.capped_chi2;
  return fit_term + k * std::log(n_obs);
}

/// The candidate's |value|/σ with its own noise scale when the scale is
/// estimated: the current scale holds the misfit the term removes.
double z_of(const Fit& x, const FineOptions& opt, double n_obs, double value, double sigma) {
  double z = std::abs(value) / sigma;
  const double dof = n_obs - x.fitted.count();
  if (opt.estimate_noise && dof > 0 && x.capped_chi2 > 0) z /= std::sqrt(x.capped_chi2 / dof);
  return z;
}

/// Positions of `sub`'s parameters (free_parameters order) within `all`'s.
std::vector<int> positions_in(const FreeSet& sub, const FreeSet& all) {
  const auto fs = free_parameters(sub), fa = free_parameters(all);
  std::vector<int> pos;
  for (const auto& x : fs)
    for (int j = 0; j < static_cast<int>(fa.size()); ++j)
      if (std::string_view(fa[j].block) == x.block && fa[j].name == x.name) pos.push_back(j);
  return pos;
}

/// A candidate as the score test sees it at the current fit: one
/// Gauss–Newton step of the augmented normal equations (the current fit's
/// inliers and whitening), which gives the χ² decrease, the value, σ and
/// correlations of the candidate to first order without a fit.
struct Score {
  double capped_chi2 = 0, bic = 0, z = 0, corr = 0, R = 1;
  std::string with;
  Eigen::VectorXd delta;  // the step, free_parameters(trial) order
};

Score score_of(const NormalEquations& ne, const FreeSet& aug, const FreeSet& trial, int t,
               const Fit& f, const FineOptions& opt, double n_obs) {
  const std::vector<int> pos = positions_in(trial, aug);
  const int n = static_cast<int>(pos.size());
  Eigen::MatrixXd H(n, n);
  Eigen::VectorXd g(n);
  for (int a = 0; a < n; ++a) {
    g[a] = ne.g[pos[a]];
    for (int b = 0; b < n; ++b) H(a, b) = ne.H(pos[a], pos[b]);
  }
  Score sc;
  const Eigen::MatrixXd C = covariance_from_information(H);
  const auto free = free_parameters(trial);
  int c = 0;
  while (free[c].name != mount_term_name(static_cast<MountTerm>(t))) ++c;
  if (C.size() == 0 || !(C(c, c) > 0)) {
    sc.capped_chi2 = f.capped_chi2;
    sc.bic = INFINITY;
    sc.corr = 1.0;
    sc.with.assign(1, '?');
    return sc;
  }
  const Eigen::VectorXd delta = -C * g;
  sc.delta = delta;
  // cost = χ²/2: the step lowers χ² by gᵀH⁻¹g.
  sc.capped_chi2 = std::max(f.capped_chi2 - g.dot(C * g), 0.0);
  Fit x;
  x.fitted = trial;
  x.capped_chi2 = sc.capped_chi2;
  x.cov = C;
  sc.bic = bic_of(x, opt, n_obs);
  const double value = f.p.terms[t] + delta[c] - opt.mount_seed.term_rad[t];
  sc.z = z_of(x, opt, n_obs, value, std::sqrt(C(c, c)));
  std::tie(sc.corr, sc.with) = worst_correlation(x, c);
  sc.R = multiple_correlation(C, c);
  return sc;
}

/// The score test may misjudge a candidate that the inlier re-judgement of
/// a fit helps: candidates this close to passing are fitted too.
constexpr double kScoreBicMargin = 10.0;
constexpr double kScoreZMargin = 0.7;

/// The terms of `family` offered on top of `f`, in table order.
std::vector<int> offered_terms(const Fit& f, TermFamily family, const TermMask& supported) {
  std::vector<int> out;
  for (int t = 0; t < kMountTermCount; ++t)
    if (offered(supported, f.fitted.terms, t, family)) out.push_back(t);
  return out;
}

/// The augmented normal equations of one pass at `f` (its inliers and
/// whitening): its parameters and the terms offered of the families asked
/// for, which score_of() scores.
struct ScoreEquations {
  FreeSet aug;
  NormalEquations ne;
  std::array<bool, 2> families{false, false};  // physical, harmonic
  bool covers(TermFamily family) const { return families[family == TermFamily::harmonic]; }
};

ScoreEquations score_equations(FineProblem& prob, const Fit& f,
                               const TermMask& supported, bool physical, bool harmonic) {
  const ObsList& obs = prob.sightings();
  ScoreEquations se;
  se.aug = f.fitted;
  se.families = {physical, harmonic};
  bool any = false;
  for (TermFamily family : {TermFamily::physical, TermFamily::harmonic}) {
    if (!se.covers(family)) continue;
    for (int t : offered_terms(f, family, supported)) se.aug.terms[t] = any = true;
  }
  if (!any) return se;  // nothing to score: no pass
  prob.whiten(f.p, f.scale);
  se.ne = normal_equations(obs, f.inlier, f.p, se.aug, false);
  add_prior(se.ne, f.p, se.aug, f.prior);
  return se;
}

/// Tries each offered term of `family` on top of `f`: every one is scored
/// from the augmented normal equations `se` of one pass at `f` (score_of);
/// those that may pass are fitted (run_fit, warm from `f`) and judged on
/// the fit. The best one that lowers the BIC, is significant (|value −
/// seed| > 3σ) and is not degenerate with a parameter already fitted, if
/// any.
/// A physical term left out because a parameter already fitted stands for
/// it on these sightings.
struct Degenerate {
  std::string with;
  double corr = 0;
};
using DegenerateTerms = std::map<int, Degenerate>;

Candidate best_addition(FineProblem& prob, const FineOptions& opt, const Fit& f,
                        double current_bic, double n_obs, TermFamily family,
                        const TermMask& supported, const ScoreEquations& se,
                        std::vector<std::string>& log, DegenerateTerms& degenerate) {
  Candidate best;
  best.bic = current_bic;
  const FreeSet& aug = se.aug;
  const NormalEquations& ne = se.ne;
  for (int t : offered_terms(f, family, supported)) {
    FreeSet trial = f.fitted;
    trial.terms[t] = true;
    const char* name = mount_term_name(static_cast<MountTerm>(t));
    const Score sc = score_of(ne, aug, trial, t, f, opt, n_obs);
    const double bar = significance_bar(family);
    if (family == TermFamily::physical && sc.corr > kDegenerate) degenerate[t] = {sc.with, sc.corr};
    if (!(sc.bic < current_bic + kScoreBicMargin && sc.z > kScoreZMargin * bar &&
          sc.corr <= kDegenerate)) {
      log.push_back(fmt::format(
          "+{}: chi2 {:.2f}, BIC {:.2f}, |value|/sigma {:.1f}, max |corr| {:.3f}, R {:.4f}{} (score "
          "test)",
          name, sc.capped_chi2, sc.bic, sc.z, sc.corr, sc.R,
          sc.corr > kDegenerate ? " (degenerate with " + sc.with + ": not fitted)" : ""));
      continue;
    }
    // The fit starts at the score test's step: a candidate with a large
    // value would otherwise cost the robust round many more iterations.
    Fit start = f;
    if (sc.delta.size() == trial.count()) start.p = plus(f.p, sc.delta, trial);
    Fit x = run_fit(prob, opt, trial, true, &start, /*estimate_scale=*/false);
    const double b = bic_of(x, opt, n_obs);
    const auto free = free_parameters(trial);
    int pos = 0;
    while (free[pos].name != name) ++pos;
    const double sigma = x.cov_ok ? std::sqrt(std::max(x.cov(pos, pos), 0.0)) : INFINITY;
    const double z = z_of(x, opt, n_obs, x.p.terms[t] - opt.mount_seed.term_rad[t], sigma);
    const auto [corr, with] = x.cov_ok ? worst_correlation(x, pos) : std::pair{1.0, std::string("?")};
    const double R = x.cov_ok ? multiple_correlation(x.cov, pos) : 1.0;
    const bool shadow = family == TermFamily::harmonic && R > kShadowed;
    log.push_back(fmt::format(
        "+{}: chi2 {:.2f}, BIC {:.2f}, |value|/sigma {:.1f}, max |corr| {:.3f}, R {:.4f}{}", name,
        x.capped_chi2, b, z, corr, R,
        corr > kDegenerate ? " (degenerate with " + with + ": not fitted)"
        : shadow           ? " (a harmonic the fitted terms explain: not fitted)"
                           : ""));
    if (family == TermFamily::physical && corr > kDegenerate) degenerate[t] = {with, corr};
    if (corr > kDegenerate || shadow) continue;
    const double bar_b = best.term < 0 ? best.bic : best.bic - kPreferEarlier;
    if (b < bar_b && z > bar) best = {t, std::move(x), b};
  }
  return best;
}


/// The terms whose prior the user gave (a finite σ): fitted with it, not
/// selected (issue 24: a near-degenerate term is shrunk, not vetoed).
/// Throws tcal::ModelError for a prior on a term the sightings cannot carry.
TermMask given_prior_terms(const FineOptions& opt, const Fit& f, const TermMask& supported) {
  TermMask m{};
  for (int t = 0; t < kMountTermCount; ++t) {
    const double s = opt.term_prior_deg[t];
    m[t] = !f.fitted.terms[t] && std::isfinite(s) && s > 0;
    if (m[t] && !supported[t])
      throw ModelError(fmt::format(
          "term {} has a prior (--term-prior) but cannot be fitted on these sightings: its basis "
          "exceeds ±{:g} at some elevation or azimuth",
          mount_term_name(static_cast<MountTerm>(t)), kMaxTermBasis));
  }
  return m;
}

/// The physical terms fitted together (issue 24): the selection adds terms
/// one at a time and needs each to stand alone, but two real terms that
/// look alike on the sightings (CA and NPAE at moderate elevations, IE and
/// TF near the horizon) each stand weakly and together strongly, and a
/// term left out is absorbed by its look-alike, which points well only
/// where the sightings are. So the selected model is held against itself
/// with every physical term the sightings can carry added (less any the
/// others reproduce exactly), and the larger is kept when its leave-one-out
/// prediction error (leave_one_out(), both under the selected fit's whitening) is
/// lower by more than the difference's standard error and the sightings
/// determine it. Not where leave-one-out is not honest (a track, thousands
/// of sightings) or has too few numbers a parameter; `review` receives the
/// evidence when it ran.
Fit review_physical(FineProblem& prob, const FineOptions& opt, Fit f, const TermMask& supported,
                    std::vector<std::string>& log, std::optional<ModelReview>& review) {
  const ObsList& obs = prob.sightings();
  FreeSet all = f.fitted;
  for (int t = 0; t < kMountTermCount; ++t)
    if (supported[t] && kMountTermTable[t].family == TermFamily::physical) all.terms[t] = true;
  if (all == f.fitted) return f;
  // Leave-one-out assumes each sighting's errors its own. Thousands of
  // sightings are a track or many sightings of a few targets, whose errors
  // they share (a track's correlated errors, one survey error a target):
  // leaving one out then keeps its twins in, and any term that fits the
  // shared errors looks predictive (10⁶ sightings of two targets, truth
  // IE only: CA, NPAE and TF taken). There the selection's own verdict,
  // on thousands of numbers per term, stands.
  if (obs.size() > kLeaveOneOutMaxSightings) return f;
  // The same for fewer sightings whose residuals are serially correlated
  // (a track: account_for_serial_correlation() found a correlation time
  // above one sighting): 3000 sightings of a 60 s drive took IE, CA, NPAE
  // and TF at ±1° where the truth is IE 0.02°.
  if (f.correlation_time > 1.0) {
    log.push_back(fmt::format(
        "review: not by leave-one-out (the residuals are serially correlated over {:.1f} "
        "sightings)",
        f.correlation_time));
    return f;
  }
  // Leave-one-out judges a model by the sightings' own leverage: with
  // fewer than five numbers a parameter its choice follows the noise (the
  // bundled 12-sighting campaign: the larger model's tail error ×3).
  if (static_cast<double>(2 * obs.size()) < 5.0 * all.count()) return f;
  // Every fit below leaves the sightings' directions at its own latency and
  // lever arm (solve() refreshes them) and its whitening: a candidate is
  // judged, and the fit returned, at its own directions.
  const bool moves = all.moves_direction();
  const auto at = [&](const Fit& x, const Fit& whitened_as) {
    if (moves) prob.set_directions(x.p);
    prob.whiten(whitened_as.p, whitened_as.scale);
  };
  Fit g = run_fit(prob, opt, all, true, &f, true);
  // A term the others reproduce to R > 0.9999 on these sightings (CA and
  // the rotation, IE and TF, all near the horizon) is not a look-alike but
  // a twin: its value would be anything. It is left out and the rest
  // refitted; a prior (--term-prior) is what fits such a term.
  if (g.cov_ok) {
    FreeSet fewer = all;
    const auto free = free_parameters(all);
    for (int j = 0; j < static_cast<int>(free.size()); ++j) {
      const auto t = mount_term_from_name(free[j].name);
      if (!t || std::string_view(free[j].block) != "mount") continue;
      const int i = static_cast<int>(*t);
      if (!f.fitted.terms[i] && !(g.prior.sigma[i] > 0) && multiple_correlation(g.cov, j) > kTwin)
        fewer.terms[i] = false;
    }
    if (fewer == f.fitted) {
      at(f, f);
      return f;
    }
    if (!(fewer == all)) {
      all = fewer;
      g = run_fit(prob, opt, all, true, &f, true);
    }
  }
  try {
    check_identifiable(obs, g.p, g.fitted, g.inlier, &g.prior);
  } catch (const ModelError&) {
    at(f, f);
    return f;  // the sightings do not determine the terms together
  }
  at(g, f);
  const LeaveOneOut lg = leave_one_out(obs, g, opt.outlier_chi2);
  at(f, f);
  const LeaveOneOut lf = leave_one_out(obs, f, opt.outlier_chi2);
  const std::vector<double>&pf = lf.capped, &pg = lg.capped;
  // The gain and its standard error over the sightings (the paired
  // differences): the larger model is taken only for a gain above its
  // standard error (the one-standard-error rule), since of two noisy
  // estimates the smaller flatters its model. Taking any gain fitted all
  // the physical terms in 13 % of bench_model_choice's campaigns without
  // mount errors and lost 1–2 % on five of its seven scenarios, for 4 %
  // on the one with sensors five times better than the profile told.
  const double n = static_cast<double>(obs.size());
  double sf = 0, sg = 0, sd = 0, sd2 = 0;
  for (std::size_t k = 0; k < obs.size(); ++k) {
    sf += pf[k], sg += pg[k];
    const double d = pf[k] - pg[k];
    sd += d, sd2 += d * d;
  }
  const double se = std::sqrt(std::max(n * (sd2 / n - (sd / n) * (sd / n)), 0.0));
  const bool take = sf - sg > se;
  // The terms of `x` that `but` does not fit.
  const auto terms_of = [](const FreeSet& x, const FreeSet& but) {
    std::vector<std::string> t;
    for (int k = 0; k < kMountTermCount; ++k)
      if (x.terms[k] && !but.terms[k]) t.emplace_back(mount_term_name(static_cast<MountTerm>(k)));
    return t;
  };
  review = ModelReview{{terms_of(f.fitted, {}), sf, rad_to_deg(lf.rms_rad())},
                       {terms_of(g.fitted, {}), sg, rad_to_deg(lg.rms_rad())},
                       sf - sg, se, take,
                       take ? "the physical terms together predict the sightings left out better, "
                              "by more than the standard error of the difference"
                            : "the physical terms together do not predict the sightings left out "
                              "better by more than the standard error of the difference"};
  log.push_back(fmt::format(
      "review: leave-one-out prediction error (capped PRESS) {:.2f} as selected, {:.2f} with "
      "{} added (gain {:.2f} ± {:.2f}): {}",
      sf, sg, fmt::join(terms_of(all, f.fitted), ","), sf - sg, se,
      take ? "added" : "kept as selected"));
  if (take) {
    // As the fit left it, and as the checks after the selection see it.
    at(g, g);
    try {
      check_identifiable(obs, g.p, g.fitted, g.inlier, &g.prior);
      return g;
    } catch (const ModelError&) {
      log.back() += " (not determined together: kept as selected)";
      review->took_all_physical = false;
      review->reason = "the physical terms together are not determined by the sightings";
    }
  }
  at(f, f);
  return f;
}

}  // namespace

LeaveOneOut leave_one_out(const ObsList& obs, const Fit& f, double cut) {
  const FreeSet& fitted = f.fitted;
  const int u = fitted.count();
  NormalEquations ne = normal_equations(obs, f.inlier, f.p, fitted, false);
  add_prior(ne, f.p, fitted, f.prior);
  const Eigen::MatrixXd C = covariance_from_information(ne.H);
  LeaveOneOut out;
  out.capped.assign(obs.size(), cut);
  if (C.size() == 0) {
    out.angle2_rad2 = INFINITY;
    out.inliers = 1;
    return out;
  }
  const Mat3 R = f.p.R();
  struct Sum {
    double a2 = 0;
    std::size_t n = 0;
    Sum& operator+=(const Sum& o) { return a2 += o.a2, n += o.n, *this; }
  };
  const Sum sum = reduce_chunks(obs.size(), Sum{}, [&](std::size_t b, std::size_t e, Sum& acc) {
    Eigen::Vector2d r;
    JacobianRows J;
    for (std::size_t k = b; k < e; ++k) {
      const Obs& o = obs[k];
      residual_and_jacobian(o, f.p, R, fitted, r, J);
      const Eigen::Matrix2d W = o.W();
      const Eigen::Vector2d w = W * r;
      Eigen::Vector2d loo = w;
      if (f.inlier[k]) {
        const Eigen::Matrix<double, 2, Eigen::Dynamic> A = W * J.leftCols(u);
        const Eigen::Matrix2d h = A * C * A.transpose();
        loo = (Eigen::Matrix2d::Identity() - h).fullPivLu().solve(w);
        const double a2 = W.triangularView<Eigen::Lower>().solve(loo).squaredNorm();
        acc.a2 += std::isfinite(a2) ? a2 : INFINITY;
        ++acc.n;
      }
      const double d2 = loo.squaredNorm();
      out.capped[k] = std::isfinite(d2) ? std::min(d2, cut) : cut;
    }
  });
  out.angle2_rad2 = sum.a2;
  out.inliers = sum.n;
  return out;
}

double LeaveOneOut::sum() const {
  double s = 0;
  for (double x : capped) s += x;
  return s;
}

bool term_supported(const ObsList& obs, MountTerm t) {
  const MountTermDef& d = kMountTermTable[static_cast<int>(t)];
  if (d.basis == TermBasis::none) return true;
  for (const auto& o : obs)
    if (!(std::abs(mount_term_basis(d, o.az, o.el)) <= kMaxTermBasis)) return false;
  return true;
}

Fit select_terms(FineProblem& prob, const FineOptions& opt, Fit f, std::vector<std::string>& log,
                 std::vector<std::string>& warnings, std::optional<ModelReview>& review) {
  const ObsList& obs = prob.sightings();
  // The χ² is capped per sighting at the outlier cut and summed over all
  // sightings, so fits that exclude different sightings compare fairly
  // (unmodelled terms make good sightings look like outliers).
  const double n_obs = 2.0 * static_cast<double>(obs.size());
  double bic = bic_of(f, opt, n_obs);
  log.push_back(fmt::format("none: chi2 {:.2f}, BIC {:.2f}", f.capped_chi2, bic));
  TermMask supported{};
  for (int t = 0; t < kMountTermCount; ++t)
    supported[t] = term_supported(obs, static_cast<MountTerm>(t));
  // Physical terms first; the harmonics only for what they leave. Once a
  // physical term is in, the next physical pass scores the harmonics too:
  // it usually adds nothing, and they are then scored at the same fit.
  // Terms with a prior given are fitted with it from the start, not selected.
  const TermMask given = given_prior_terms(opt, f, supported);
  if (given != TermMask{}) {
    FreeSet with = f.fitted;
    for (int t = 0; t < kMountTermCount; ++t) with.terms[t] = with.terms[t] || given[t];
    f = run_fit(prob, opt, with, true, &f, true);
    bic = bic_of(f, opt, n_obs);
  }
  std::optional<ScoreEquations> se;  // at f
  bool added = false;
  DegenerateTerms degenerate;
  for (TermFamily family : {TermFamily::physical, TermFamily::harmonic}) while (true) {
    if (!se || !se->covers(family))
      se = score_equations(prob, f, supported, family == TermFamily::physical,
                           family == TermFamily::harmonic || added);
    Candidate c = best_addition(prob, opt, f, bic, n_obs, family, supported, *se, log, degenerate);
    if (c.term < 0) break;
    se.reset();
    added = true;
    // The noise scale was held while candidates competed; with the term
    // accepted, it is estimated again (the residuals shrank). The refit
    // starts as the candidate's fit did, from every sighting at the same
    // scale, so the candidate's first round stands for its own.
    f = opt.estimate_noise ? run_fit(prob, opt, c.fit.fitted, true, &c.fit, true, true)
                           : std::move(c.fit);
    bic = bic_of(f, opt, n_obs);
  }
  if (opt.estimate_noise) f = review_physical(prob, opt, std::move(f), supported, log, review);
  // Every physical term the sightings can carry but the selection left
  // out is held at its seed; the covariance allows for what it could be
  // (account_for_absorbed_terms()).
  for (int t = 0; t < kMountTermCount; ++t)
    f.absorbed[t] = supported[t] && !f.fitted.terms[t] &&
                    kMountTermTable[t].family == TermFamily::physical;
  // Every physical term left out because a fitted parameter stands for it
  // is said (issue 31): that parameter absorbs the term, which holds the
  // pointing where the sightings are and nowhere else.
  const auto [el_lo, el_hi] = elevation_span_deg(obs);
  for (const auto& [t, d] : degenerate) {
    if (f.fitted.terms[t]) continue;
    const char* name = mount_term_name(static_cast<MountTerm>(t));
    const double tol = f.prior.sigma[t] > 0 ? rad_to_deg(f.prior.sigma[t]) : kTermToleranceDeg;
    warnings.push_back(fmt::format(
        "{} ({}) cannot be told apart from {} on these sightings (correlation {:.3f}): not "
        "fitted, so {} absorbs it, and {}'s σ includes what {} could be ({:g}° 1σ, a "
        "turntable's tolerance; --term-prior {}=DEG to say yours). The pointing holds at the "
        "sightings' elevations ({:.1f}° to {:.1f}°), not beyond. Sightings over a wider range of "
        "elevations separate them (tcal plan --choose picks such stops)",
        name, kMountTermTable[t].meaning, d.with, d.corr, d.with, d.with, name, tol, name, el_lo,
        el_hi));
  }
  return f;
}

}  // namespace tcal::fine_detail
