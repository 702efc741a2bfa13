// Fine calibration (fine.hpp): validation, the paper's eq. 11, and the
// orchestration of the robust maximum-likelihood fit. The pieces live in
// fine_problem.cpp (problem set-up, solve), fine_robust.cpp (robust start and
// exclusion), fine_terms.cpp (term selection), fine_covariance.cpp and
// fine_diagnostics.cpp.
#include "tcal/fine.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <condition_variable>
#include <deque>
#include <exception>
#include <mutex>
#include <numeric>
#include <random>
#include <sstream>
#include <thread>

#include "fine_fit.hpp"
#include "tcal/closest_name.hpp"
#include "tcal/error.hpp"
#include "tcal/number.hpp"
#include "tcal/wahba.hpp"

namespace tcal {

using namespace fine_detail;

FineMethod parse_fine_method(const std::string& s, const std::string& flag) {
  if (s == "paper" || s == "eq11") return FineMethod::paper;
  if (s == "svd") return FineMethod::svd;
  if (s == "ml" || s == "default") return FineMethod::ml;
  throw InputError(flag + ": expected paper, svd or ml, got '" + s + "'");
}

const char* to_string(FineMethod m) {
  switch (m) {
    case FineMethod::paper: return "paper";
    case FineMethod::svd: return "svd";
    case FineMethod::ml: return "ml";
  }
  return "?";
}

namespace {
/// The mount term a misspelt name most likely means, or empty.
std::string closest_term(const std::string& name) {
  std::vector<std::string> names;
  for (const auto& d : kMountTermTable) names.emplace_back(d.name);
  return closest_key(name, names);
}
}  // namespace

void parse_term_selection(const std::string& text, TermSelection& sel,
                          std::array<bool, kMountTermCount>& list, const std::string& flag) {
  list.fill(false);
  if (text == "auto") return void(sel = TermSelection::automatic);
  if (text == "none") return void(sel = TermSelection::none);
  if (text == "all") return void(sel = TermSelection::all);
  sel = TermSelection::list;
  std::istringstream ss(text);
  std::string name;
  int count = 0;
  while (std::getline(ss, name, ',')) {
    const auto t = mount_term_from_name(name);
    if (!t) {
      const std::string guess = closest_term(name);
      throw InputError(flag + ": unknown term '" + name + "'" +
                       (guess.empty() ? "" : " (did you mean '" + guess + "'?)") +
                       "; use auto, none, all or a list of " + mount_term_names());
    }
    if (list[static_cast<int>(*t)]) throw InputError(flag + ": term '" + name + "' given twice");
    list[static_cast<int>(*t)] = true;
    ++count;
  }
  if (count == 0 || text.back() == ',')
    throw InputError(flag + ": expected auto, none, all or a list of term names, got '" + text + "'");
}

void parse_term_prior(const std::string& text, std::array<double, kMountTermCount>& prior,
                      std::array<bool, kMountTermCount>& seen, const std::string& flag) {
  const auto eq = text.find('=');
  const std::string name = text.substr(0, eq);
  const auto t = mount_term_from_name(name);
  if (eq == std::string::npos || !t) {
    const std::string guess = t ? std::string() : closest_term(name);
    throw InputError(fmt::format("{}: expected TERM=DEG or TERM=none with TERM one of {}, got '{}'{}",
                                 flag, mount_term_names(), text,
                                 guess.empty() ? "" : " (did you mean '" + guess + "'?)"));
  }
  const int i = static_cast<int>(*t);
  if (seen[i]) throw InputError(fmt::format("{}: term '{}' given twice", flag, name));
  const std::string v = text.substr(eq + 1);
  if (v == "none") {
    prior[i] = INFINITY;
  } else {
    const ParsedNumber x = parse_number(v);
    // Below 1e-9° (4 µas) a prior is a constant: fix the term by its seed.
    if (x.status != NumberStatus::ok || !(x.value >= 1e-9 && x.value <= 90))
      throw InputError(fmt::format(
          "{}: the prior sigma of {} must be a number of degrees in [1e-09, 90] or none, got '{}'",
          flag, name, v));
    prior[i] = x.value;
  }
  seen[i] = true;
}

void apply_term_priors(const std::vector<std::string>& specs, FineOptions& opt,
                       const std::string& flag) {
  std::array<bool, kMountTermCount> seen{};
  for (const auto& p : specs) parse_term_prior(p, opt.term_prior_deg, seen, flag);
  if (!specs.empty() && opt.method != FineMethod::ml)
    throw InputError(flag + ": mount terms are fitted by method ml only");
  for (int t = 0; t < kMountTermCount; ++t) {
    const bool fitted = opt.terms == TermSelection::automatic || opt.terms == TermSelection::all ||
                        (opt.terms == TermSelection::list && opt.term_list[t]);
    if (seen[t] && std::isfinite(opt.term_prior_deg[t]) && !fitted)
      throw InputError(fmt::format("{}: {} is not fitted (terms {}): a prior needs the term fitted",
                                   flag, mount_term_name(static_cast<MountTerm>(t)),
                                   opt.terms == TermSelection::none ? "none" : "listed without it"));
  }
}

Eigen::Matrix3d eq11_matrix(const std::array<Eigen::Vector3d, 3>& t,
                            const std::array<Eigen::Vector3d, 3>& i) {
  Eigen::Matrix3d Mt, Mi;
  for (int k = 0; k < 3; ++k) {
    Mt.col(k) = t[k];
    Mi.col(k) = i[k];
  }
  const double det = Mi.determinant();
  if (!(std::abs(det) > 1e-12))
    throw ModelError(fmt::format(
        "eq. 11: the three INS-frame directions are coplanar (det = {:.3g}); change the target "
        "or the vehicle attitude between sightings",
        det));
  return Mt * Mi.inverse();
}

namespace {

/// Covariance of eq. 11's rotation (as the manifold tangent, fine_problem.hpp)
/// by sampling: each sighting's measured LOS is moved by a draw of its
/// residual covariance (the noise model propagated, Σ_k = W_k⁻¹ W_k⁻ᵀ) and
/// eq. 11 with its nearest rotation is solved again; 4000 seeded draws give
/// the σ to ≈1 %.
Eigen::MatrixXd eq11_covariance(const ObsList& obs, const Params& p, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g;
  const Mat3 R0 = p.R();
  constexpr int kDraws = 4000;
  Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
  std::array<Vec3, 3> t, i;
  for (int k = 0; k < 3; ++k) i[k] = obs[k].u_i;
  for (int d = 0; d < kDraws; ++d) {
    for (int k = 0; k < 3; ++k) {
      const Eigen::Vector2d z(g(rng), g(rng));
      const Eigen::Vector2d delta = obs[k].W().inverse() * z;  // covariance W⁻¹W⁻ᵀ = Σ
      t[k] = (obs[k].measured(p.terms) - obs[k].E().transpose() * delta).normalized();
    }
    const Eigen::AngleAxisd aa(nearest_rotation(eq11_matrix(t, i)) * R0.transpose());
    const Vec3 rot = aa.angle() * aa.axis() / kTangentToRotation;
    C += rot * rot.transpose();
  }
  return C / kDraws;
}

/// Eq. 11 on exactly three sightings, written out as its nearest rotation.
FineResult paper_method(FineProblem& prob, const FineOptions& opt, FineResult out) {
  const ObsList& obs = prob.sightings();
  if (obs.size() != 3)
    throw ModelError(fmt::format("--method paper (eq. 11) takes exactly three sightings, got {}",
                                 obs.size()));
  std::array<Vec3, 3> t, i;
  for (int k = 0; k < 3; ++k) {
    t[k] = obs[k].measured(opt.mount_seed.term_rad);
    i[k] = obs[k].u_i;
  }
  const Mat3 M = eq11_matrix(t, i);
  out.eq11_matrix = M;
  out.eq11_orthogonality_error = orthogonality_error(M);
  Fit f;
  f.p = start_params(opt);
  f.p.set_R(nearest_rotation(M));
  f.inlier.assign(3, true);
  prob.whiten(f.p, f.scale);
  out.calibration.T_i_t = f.p.R();
  out.calibration.mount.term_rad = f.p.terms;
  fill_residuals(out, prob, f);
  out.dof = 3;
  out.robust = false;
  out.status = {Termination::convergence, 0, "closed form (eq. 11), no iterations"};
  out.noise_method = "given (eq. 11 has no redundancy to estimate it)";
  out.noise_given = out.noise_used = opt.noise;
  f.cov = eq11_covariance(obs, f.p, opt.seed);
  f.cov_ok = true;
  fill_uncertainty(out, obs, f);
  return out;
}

/// The terms the fit starts with, from the options; checks that each
/// requested term can be carried by the data.
TermMask initial_terms(const ObsList& obs, const FineOptions& opt, bool ml) {
  TermMask m{};
  if (opt.terms == TermSelection::list) m = opt.term_list;
  if (opt.terms == TermSelection::all)
    for (int t = 0; t < kMountTermCount; ++t) m[t] = term_supported(obs, static_cast<MountTerm>(t));
  if (!ml && count_fitted(m) > 0)
    throw InputError("mount terms are fitted by the ml method only (drop --terms or --method svd)");
  for (int t = 0; t < kMountTermCount; ++t)
    if (m[t] && !term_supported(obs, static_cast<MountTerm>(t)))
      throw ModelError(fmt::format(
          "term {} cannot be fitted on these sightings: its basis exceeds ±{:g} at some "
          "elevation or azimuth (TX needs |E| ≥ 5.7°)",
          mount_term_name(static_cast<MountTerm>(t)), kMaxTermBasis));
  return m;
}

/// Every parameter the fit starts with, and the checks the request needs:
/// the lever arm only from near targets, the latency only from rates that
/// determine it (else it stays at 0, and a warning says why).
FreeSet initial_free_set(const ObsList& obs, const FineOptions& opt, bool ml) {
  FreeSet free;
  free.terms = initial_terms(obs, opt, ml);
  free.lever_arm = opt.estimate_lever_arm;
  if (free.lever_arm && !ml)
    throw InputError("--estimate-lever-arm needs --method ml");
  if (free.lever_arm && std::none_of(obs.begin(), obs.end(), [](const Obs& o) { return o.near; }))
    throw ModelError(
        "the lever arm cannot be estimated from these sightings: it shows only in targets at a "
        "finite range (target positions); these have none (give --lever-arm instead)");
  free.latency = ml && !opt.latency_s && has_rates(obs);
  return free;
}

/// The start (weighted SVD at the given parameters) and the check that the
/// sightings determine what is to be fitted, before any solve: a parameter
/// the design cannot separate would let the fit wander along the
/// degenerate direction (CA against the azimuth index at the horizon, say).
/// An undetermined latency is dropped (it was not asked for); anything
/// else is refused.
void check_request(FineProblem& prob, const FineOptions& opt, FreeSet& free,
                   std::vector<std::string>& warnings) {
  if (free.extra() == 0) return;
  const ObsList& obs = prob.sightings();
  Params start = start_params(opt);
  prob.whiten(start, NoiseScale{});
  std::vector<std::size_t> all(obs.size());
  std::iota(all.begin(), all.end(), 0);
  start.set_R(weighted_svd_rotation(obs, all, start.terms));
  prob.whiten(start, NoiseScale{});
  if (free.latency) {
    FreeSet with = free;
    with.terms = {};
    with.lever_arm = false;
    try {
      check_identifiable(obs, start, with, {});
    } catch (const ModelError&) {
      free.latency = false;
      warnings.push_back(
          "the latency is not estimated: the INS rates of these sightings do not determine it "
          "(too little turning, or turning that a fixed rotation explains; drive turns both "
          "ways, SPEC 5.1), so it is taken as 0 (give --latency to set it)");
    }
  }
  const TermPrior prior = term_prior(opt);
  if (free.extra() > 0) check_identifiable(obs, start, free, {}, &prior);
}

/// The priors of the fitted terms and those the prior determined more than
/// the data did: posterior variance above half the prior's, i.e. the data's
/// information after the other parameters below the prior's.
void report_priors(FineResult& out, const ObsList& obs, const Fit& f) {
  int pos = 3;
  for (int t = 0; t < kMountTermCount; ++t) {
    if (!f.fitted.terms[t]) continue;
    const double s = f.prior.sigma[t];
    if (s > 0) {
      out.term_prior_deg[t] = rad_to_deg(s);
      // Without a covariance nothing can be said either way.
      const double var = f.cov_ok && f.cov.rows() > pos ? f.cov(pos, pos) : 0.0;
      out.term_prior_dominates[t] = var > 0.5 * s * s;
      if (out.term_prior_dominates[t]) {
        const auto [el_lo, el_hi] = elevation_span_deg(obs);
        out.warnings.push_back(fmt::format(
            "{} ({}) is determined more by its prior (σ {:.4g}°) than by these sightings "
            "({:.1f}° to {:.1f}° of elevation): its value and σ are mostly the prior's",
            mount_term_name(static_cast<MountTerm>(t)), kMountTermTable[t].meaning,
            rad_to_deg(s), el_lo, el_hi));
      }
    }
    ++pos;
  }
}

void report_noise(FineResult& out, const FineOptions& opt, const Fit& f) {
  out.noise_given = opt.noise;
  out.noise_method = opt.estimate_noise ? f.noise_method : "given (as asked)";
  out.noise_factor = f.scale.theta;
  out.noise_redundancy = f.noise_redundancy;
  out.noise_used = opt.noise.scaled(std::sqrt(f.scale.theta[kInsGroup]),
                                    std::sqrt(f.scale.theta[kLosGroup]));
  out.noise_positions = opt.estimate_noise ? f.positions : PositionNoise{};
  if (f.scale.position > 0) {
    out.noise_used.position_m = opt.noise.position_m * std::sqrt(f.scale.position);
    const double times = std::sqrt(f.scale.position);
    constexpr double kFarOff = 10.0;  // a factor no survey or GNSS mode explains
    if (times > kFarOff || times < 1.0 / kFarOff)
      out.warnings.push_back(fmt::format(
          "the target positions' error is estimated at {:.3g} m, {:.3g}× the {:.3g} m given: the "
          "sightings weight them so; check the target survey and the vehicle GNSS mode, and give "
          "the figure (--sigma-position) if it is known",
          out.noise_used.position_m, times, opt.noise.position_m));
  }
}

/// The calibration's time and lever-arm blocks from the fit.
void report_time_and_lever(FineResult& out, const FineOptions& opt, const Fit& f) {
  Calibration& cal = out.calibration;
  cal.latency_s = f.p.latency_s;
  out.latency_fitted = f.fitted.latency;
  if (const Parameter* t = out.parameters.find("latency_s"); t && t->fitted)
    cal.latency_sigma_s = t->sigma;
  cal.lever_arm_i_m = opt.lever_arm_i_m;
  out.lever_arm_fitted = f.fitted.lever_arm;
  if (!f.fitted.lever_arm) return;
  cal.lever_arm_i_m = Eigen::Vector3d(f.p.lever_i_m[0], f.p.lever_i_m[1], f.p.lever_i_m[2]);
  const Eigen::MatrixXd C = out.parameters.covariance_of({"lever_x_m", "lever_y_m", "lever_z_m"});
  cal.lever_arm_sigma_m = C.diagonal().cwiseMax(0.0).cwiseSqrt();
  // Far targets carry a lever arm only as ρ⁻¹: a 1 m arm is 0.006° at 10 km.
  const double worst = cal.lever_arm_sigma_m->maxCoeff();
  if (worst > 0.5)
    out.warnings.push_back(fmt::format(
        "the lever arm is determined only to ±{:.2f} m (1σ): it shows in targets within a few km, "
        "in several directions; give it with --lever-arm if it was measured",
        worst));
}

}  // namespace

namespace fine_detail {

void fill_residuals(FineResult& out, FineProblem& prob, const Fit& f, bool release) {
  const ObsList& obs = prob.sightings();
  out.residuals.clear();
  out.residuals.reserve(obs.size());
  double sum2 = 0;
  out.chi2 = 0;
  out.used = 0;
  const Mat3 R = f.p.R();
  for (std::size_t k = 0; k < obs.size(); ++k) {
    const Obs& o = obs[k];
    const Eigen::Vector2d r = residual_of(o, R, f.p.terms);
    SightingResidual sr;
    sr.id = obs.id(k);
    sr.line = o.line;
    sr.az_deg = rad_to_deg(r[0]);
    sr.el_deg = rad_to_deg(r[1]);
    sr.total_deg = rad_to_deg(r.norm());
    sr.normalized = (o.W() * r).norm();
    sr.outlier = !f.inlier[k];
    if (f.inlier[k]) {
      sum2 += r.squaredNorm();
      out.chi2 += sr.normalized * sr.normalized;
      ++out.used;
    }
    out.residuals.push_back(std::move(sr));
    if (release && (k + 1) % kObsBlock == 0) prob.release_block(k / kObsBlock);
  }
  out.excluded = obs.size() - out.used;
  out.rms_deg = out.used ? rad_to_deg(std::sqrt(sum2 / out.used)) : 0.0;
}

}  // namespace fine_detail

/// The sightings are prepared on a second thread while the caller goes on
/// reading: parsing a row and preparing it cost about the same, and neither
/// needs the other's result. They go over in batches, at most kInFlight
/// waiting, and are prepared in order, so the result does not depend on
/// the thread. A batch too small to fill is prepared on the caller's thread.
struct FineSightings::Impl {
  static constexpr std::size_t kBatch = 4096, kInFlight = 2;
  FineOptions opt;
  ObsList obs;  // the worker's while it runs
  AttitudeSpan span;
  std::size_t added = 0;
  std::vector<Sighting> batch;
  std::mutex m;
  std::condition_variable cv;
  std::deque<std::vector<Sighting>> queue;
  bool closing = false;
  std::exception_ptr error;
  std::thread worker;

  ~Impl() {
    if (!worker.joinable()) return;
    {
      const std::lock_guard<std::mutex> lock(m);
      closing = true;
    }
    cv.notify_all();
    worker.join();
  }

  void prepare(const std::vector<Sighting>& b) {
    append_prepared(obs, b, opt.noise, opt.latency_s.value_or(0.0), opt.lever_arm_i_m,
                    movable(opt));
  }

  void run() {
    for (;;) {
      std::vector<Sighting> b;
      {
        std::unique_lock<std::mutex> lock(m);
        cv.wait(lock, [&] { return closing || !queue.empty(); });
        if (queue.empty()) return;  // closing, nothing left
        b = std::move(queue.front());
        queue.pop_front();
      }
      cv.notify_all();
      try {
        prepare(b);
      } catch (...) {
        {
          const std::lock_guard<std::mutex> lock(m);
          error = std::current_exception();
          queue.clear();
        }
        cv.notify_all();  // a producer waiting for room rethrows it
        return;
      }
    }
  }

  /// Hands the current batch to the worker (started with the first one).
  void hand_over() {
    if (!worker.joinable()) worker = std::thread([this] { run(); });
    std::unique_lock<std::mutex> lock(m);
    cv.wait(lock, [&] { return queue.size() < kInFlight || error; });
    if (error) std::rethrow_exception(error);
    queue.push_back(std::move(batch));
    batch.clear();
    lock.unlock();
    cv.notify_all();
  }

  /// Every sighting prepared, the worker stopped; rethrows its failure.
  void finish() {
    if (worker.joinable()) {
      {
        const std::lock_guard<std::mutex> lock(m);
        closing = true;
      }
      cv.notify_all();
      worker.join();
      if (error) std::rethrow_exception(error);
    }
    prepare(batch);
    batch.clear();
  }
};

FineSightings::FineSightings(FineOptions options) : impl_(std::make_unique<Impl>()) {
  impl_->opt = std::move(options);
}
FineSightings::FineSightings(FineSightings&&) noexcept = default;
FineSightings& FineSightings::operator=(FineSightings&&) noexcept = default;
FineSightings::~FineSightings() = default;

FineSightings::Impl& FineSightings::impl() const {
  if (!impl_) throw std::logic_error("FineSightings used after it was moved or calibrated");
  return *impl_;
}

void FineSightings::add(const Sighting& s) {
  Impl& in = impl();
  check_preparable(s);  // here, not on the worker: the error belongs to this call
  in.span.add(s.attitude);
  in.batch.push_back(s);
  ++in.added;
  if (in.batch.size() >= Impl::kBatch) in.hand_over();
}
void FineSightings::reserve(std::size_t n) {
  Impl& in = impl();
  if (!in.worker.joinable()) in.obs.reserve(n);
}
std::size_t FineSightings::size() const { return impl().added; }
const FineOptions& FineSightings::options() const { return impl().opt; }

FineResult fine_calibrate(const std::vector<Sighting>& sightings, const FineOptions& opt) {
  // Before any sighting is prepared, as fine.hpp promises.
  if (sightings.size() < 2)
    throw ModelError(fmt::format("fine calibration needs at least two sightings, got {}",
                                 sightings.size()));
  FineSightings in(opt);
  in.reserve(sightings.size());
  for (const Sighting& s : sightings) in.add(s);
  return fine_calibrate(std::move(in));
}

FineResult fine_calibrate(FineSightings&& sightings) {
  // Taken over: the prepared sightings are freed when the fit is done.
  sightings.impl();  // not moved from
  const std::unique_ptr<FineSightings::Impl> in = std::move(sightings.impl_);
  in->finish();
  const FineOptions& opt = in->opt;
  FineProblem prob(std::move(in->obs), opt.noise);
  const ObsList& obs = prob.sightings();
  FineResult out;
  out.method = opt.method;
  out.robust = opt.robust;
  out.fixed_mount = in->span.all_zero;
  if (obs.size() < 2)
    throw ModelError(fmt::format("fine calibration needs at least two sightings, got {}",
                                 obs.size()));
  check_geometry(obs, in->span, out.warnings);
  if (opt.method == FineMethod::paper) {
    // Eq. 11 estimates neither block: the given latency and lever arm stay.
    FineResult r = paper_method(prob, opt, std::move(out));
    r.calibration.latency_s = opt.latency_s.value_or(0.0);
    r.calibration.lever_arm_i_m = opt.lever_arm_i_m;
    return r;
  }

  const bool ml = opt.method == FineMethod::ml;
  FreeSet requested = initial_free_set(obs, opt, ml);
  const int u = requested.count();
  if (static_cast<int>(2 * obs.size()) - u < 1)
    throw ModelError(fmt::format(
        "{} parameters cannot be estimated from {} numbers ({} sightings): fit fewer terms or "
        "add sightings",
        u, 2 * obs.size(), obs.size()));
  check_request(prob, opt, requested, out.warnings);
  Fit f = run_fit(prob, opt, requested, ml);
  std::vector<std::string> selection_warnings;
  if (opt.terms == TermSelection::automatic && ml)
    f = select_terms(prob, opt, std::move(f), out.term_selection_log, selection_warnings,
                     out.model_review);
  refuse_hopeless(obs, f, !opt.estimate_noise);
  out.terms_fitted = f.fitted.terms;
  report_priors(out, obs, f);
  account_for_absorbed_terms(obs, f);
  out.status = f.status;
  out.correlation_time = f.correlation_time;
  out.correlation_lags = f.correlation_lags;
  report_noise(out, opt, f);
  out.calibration.T_i_t = f.p.R();
  out.calibration.mount.term_rad = f.p.terms;
  fill_uncertainty(out, obs, f);
  // Not on a track: leaving one sighting out keeps its correlated
  // neighbours in, and the figure would flatter the fit.
  if (ml && obs.size() <= kLeaveOneOutMaxSightings && !(f.correlation_time > 1.0)) {
    // Under the fit's own whitening, which the fit and the review leave.
    out.held_out_rms_deg = rad_to_deg(leave_one_out(obs, f, opt.outlier_chi2).rms_rad());
  }
  report_time_and_lever(out, opt, f);
  fill_residuals(out, prob, f, true);  // the last use of the sightings
  out.dof = static_cast<int>(2 * out.used) - f.fitted.count();
  fit_warnings(out);
  out.warnings.insert(out.warnings.end(), selection_warnings.begin(), selection_warnings.end());
  return out;
}

}  // namespace tcal
