// The in-service monitor (monitor.hpp, issue 29 part 3): check()'s
// per-sighting normalised residual, its innovation against the stream's
// posterior, a CUSUM on the innovations and a sliding window of check()'s
// correction fit.
//
// Conventions: degrees (s, m) at the interface, radians and the fit's
// internal parameters inside (check_model.hpp). The window is a ring of
// the last N sightings' whitened rows (A = W J, e = W r: 2u + 2 numbers a
// sighting, u the correction's parameters), allocated once; its sums
// F = Σ AᵀA, b = Σ Aᵀe, Σ|e|² are kept by adding the new sighting and
// subtracting the one that leaves, and recomputed from the ring every N
// sightings so that rounding does not accumulate on an endless stream.
#include "tcal/monitor.hpp"

#include <fmt/format.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <limits>

#include "check_model.hpp"
#include "fine_fit.hpp"
#include "tcal/error.hpp"

namespace tcal {

double cusum_arl(double h, double k, int states) {
  // States: 0 the atom {0} … [0, w/2], i ≥ 1 the interval of centre i w,
  // w = 2h / (2m − 1); the step X = E − (1 + k), E ~ Exp(1).
  const int m = std::max(states, 2);
  const double w = 2.0 * h / (2.0 * m - 1.0), c = 1.0 + k;
  auto G = [](double x) { return x > 0 ? -std::expm1(-x) : 0.0; };  // P(E ≤ x)
  Eigen::MatrixXd A = Eigen::MatrixXd::Identity(m, m);
  for (int i = 0; i < m; ++i) {
    const double z = i * w;
    A(i, 0) -= G(0.5 * w - z + c);
    for (int j = 1; j < m; ++j) A(i, j) -= G((j + 0.5) * w - z + c) - G((j - 0.5) * w - z + c);
  }
  const Eigen::VectorXd L = A.partialPivLu().solve(Eigen::VectorXd::Ones(m));
  return L[0];
}

double cusum_threshold(double arl0, double k) {
  double lo = 0.0, hi = 1.0;
  while (cusum_arl(hi, k) < arl0 && hi < 1e4) hi *= 2.0;
  for (int i = 0; i < 60 && hi - lo > 1e-6 * hi; ++i) {
    const double mid = 0.5 * (lo + hi);
    (cusum_arl(mid, k) < arl0 ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

struct Monitor::State {
  Calibration cal;
  MonitorOptions opt;
  check_detail::CheckModel model;
  std::vector<std::string> model_notes;
  Eigen::Matrix3d R;
  int u = 0;
  // The window: `ring` holds `capacity` rows of 2u + 2 numbers; `filled`
  // of them are used, the oldest at `head`.
  std::vector<double> ring;
  std::size_t capacity = 0, filled = 0, head = 0, since_recompute = 0;
  Eigen::MatrixXd F;
  Eigen::VectorXd b;
  double e2 = 0.0;
  // The stream's posterior of the correction under the null (the stored
  // error constant, prior C0): information sums over every sighting so far.
  Eigen::MatrixXd Fs;
  Eigen::VectorXd bs;
  // The dof of the calibration's noise scale (+inf when given).
  double nu0 = std::numeric_limits<double>::infinity();
  // The detector.
  double h = 0.0, S = 0.0, max_S = 0.0;
  std::size_t count = 0, alarms = 0;
  bool in_alarm = false;
  std::optional<std::size_t> first_alarm;
  std::string first_alarm_id;
  double sum_d2 = 0.0, sum_i2 = 0.0;

  std::size_t row() const { return static_cast<std::size_t>(2 * u + 2); }
  void add_row(const double* x, double sign) {
    const Eigen::Map<const Eigen::Matrix<double, 2, Eigen::Dynamic>> A(x, 2, u);
    const Eigen::Map<const Eigen::Vector2d> e(x + 2 * u);
    F.noalias() += sign * (A.transpose() * A);
    b.noalias() += sign * (A.transpose() * e);
    e2 += sign * e.squaredNorm();
  }
  void recompute() {
    F.setZero();
    b.setZero();
    e2 = 0.0;
    for (std::size_t i = 0; i < filled; ++i)
      add_row(ring.data() + ((head + i) % capacity) * row(), 1.0);
    since_recompute = 0;
  }
  void push(const check_detail::SightingTerms& t) {
    std::size_t slot;
    if (filled == capacity) {
      slot = head;
      add_row(ring.data() + slot * row(), -1.0);
      head = (head + 1) % capacity;
    } else {
      slot = (head + filled) % capacity;
      ++filled;
    }
    double* x = ring.data() + slot * row();
    Eigen::Map<Eigen::Matrix<double, 2, Eigen::Dynamic>>(x, 2, u) = t.A;
    Eigen::Map<Eigen::Vector2d>(x + 2 * u) = t.e;
    add_row(x, 1.0);
    if (++since_recompute >= capacity) recompute();
  }
};

Monitor::Monitor(const Calibration& cal, const StoredUncertainty& u, MonitorOptions options)
    : st_(std::make_unique<State>()) {
  if (cal.kind != CalibrationKind::fine)
    throw InputError(
        "monitor: a coarse calibration has no covariance to test against; monitor a fine one");
  if (options.window < 3)
    throw InputError(fmt::format("monitor: a window of {} sightings; at least 3", options.window));
  if (!(options.arl0 > 1) || !std::isfinite(options.arl0))
    throw InputError(fmt::format("monitor: ARL0 {} must be a number above 1", options.arl0));
  if (!(options.k >= 0) || !std::isfinite(options.k))
    throw InputError(fmt::format("monitor: k {} must be a number ≥ 0", options.k));
  State& s = *st_;
  s.cal = cal;
  s.opt = std::move(options);
  s.model = check_detail::check_model(cal, u, s.opt.check, s.model_notes);
  s.R = s.model.p.R();
  s.u = s.model.size();
  s.capacity = s.opt.window;
  s.ring.assign(s.capacity * s.row(), 0.0);
  s.F = Eigen::MatrixXd::Zero(s.u, s.u);
  s.b = Eigen::VectorXd::Zero(s.u);
  s.Fs = Eigen::MatrixXd::Zero(s.u, s.u);
  s.bs = Eigen::VectorXd::Zero(s.u);
  s.h = cusum_threshold(s.opt.arl0, s.opt.k);
  // ν0: check's noise dof from the file alone: the redundancy of a common
  // factor, the total redundancy over variance components (the sightings'
  // shares, Satterthwaite's weights in check(), are not known in advance).
  const StoredUncertainty& sx = s.model.sx;
  if (sx.noise_source == "noise_estimation") {
    const double nu = sx.noise_method.rfind("common factor", 0) == 0 ? sx.redundancy[1]
                      : sx.noise_method.rfind("variance components", 0) == 0
                          ? sx.redundancy[0] + sx.redundancy[1] + sx.position_redundancy
                          : 0.0;
    if (nu > 0) s.nu0 = nu;
  }
}

Monitor::~Monitor() = default;
Monitor::Monitor(Monitor&&) noexcept = default;
Monitor& Monitor::operator=(Monitor&&) noexcept = default;

std::vector<MonitorEvent> Monitor::feed(const Sighting& sg) {
  State& s = *st_;
  fine_detail::check_preparable(sg);
  const NoiseModel& nm = s.model.sx.noise_given;
  fine_detail::FineProblem prob(
      fine_detail::prepare(std::vector<Sighting>{sg}, nm, s.cal.latency_s, s.cal.lever_arm_i_m),
      nm);
  prob.whiten(s.model.p, s.model.scale);
  const check_detail::SightingTerms t =
      check_detail::sighting_terms(s.model, prob.sightings()[0], s.R);
  // The innovation: the sighting against the stream's posterior so far,
  // P = (I + C0 F)⁻¹ C0, δ̂ = −P b (C0 may be singular), ν = e + A δ̂ with
  // covariance I + A P Aᵀ. Under the null the innovations are independent
  // and ν'(I + A P Aᵀ)⁻¹ν is χ²₂ (the prediction-error decomposition); the
  // first equals d².
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(s.u, s.u);
  Eigen::MatrixXd P = (I + s.model.C0 * s.Fs).partialPivLu().solve(s.model.C0);
  P = 0.5 * (P + P.transpose());
  const Eigen::VectorXd dhat = -P * s.bs;
  const Eigen::Vector2d nu = t.e + t.A * dhat;
  const Eigen::Matrix2d Sn = Eigen::Matrix2d::Identity() + t.A * P * t.A.transpose();
  const double innovation2 = nu.dot(Sn.ldlt().solve(nu));
  // The noise scale is an estimate (ν0 dof from the calibration) that the
  // stream refines: with the scale ratio ŝ = (ν0 + Σ innovation²) / (ν0 + 2n)
  // over the sightings before, f = innovation² / (2 ŝ) is F(2, ν0 + 2n) and
  // x = −ln P(F > f) = (ν/2) ln(1 + innovation² / (ν ŝ)) is Exp(1), the
  // standardised recursive residuals of the conjugate model being
  // independent; ν = ∞ (given noise): x = innovation² / 2.
  const double nu_n = s.nu0 + 2.0 * static_cast<double>(s.count);
  const double shat = std::isinf(nu_n) ? 1.0 : (s.nu0 + s.sum_i2) / nu_n;
  const double x =
      std::isinf(nu_n) ? 0.5 * innovation2 : 0.5 * nu_n * std::log1p(innovation2 / (nu_n * shat));
  s.Fs.noalias() += t.A.transpose() * t.A;
  s.bs.noalias() += t.A.transpose() * t.e;
  s.push(t);
  ++s.count;
  s.sum_d2 += t.normalized2;
  s.sum_i2 += innovation2;
  s.S = std::max(0.0, s.S + x - 1.0 - s.opt.k);
  s.max_S = std::max(s.max_S, s.S);

  std::vector<MonitorEvent> events;
  MonitorEvent ev;
  ev.index = s.count;
  ev.id = sg.id;
  ev.normalized2 = t.normalized2;
  ev.innovation2 = innovation2;
  ev.score = x;
  ev.noise_scale = shat;
  ev.statistic = s.S;
  ev.alarm = s.alarms;
  events.push_back(ev);
  // One alarm an episode: the next needs the statistic back at 0 first
  // (the residuals in control again), so that a lasting change raises one
  // alarm and not one every few sightings.
  if (s.in_alarm && s.S == 0.0) s.in_alarm = false;
  const bool alarm = !s.in_alarm && s.S > s.h;
  if (alarm) {
    ++s.alarms;
    if (!s.first_alarm) s.first_alarm = s.count, s.first_alarm_id = sg.id;
    MonitorEvent a = ev;
    a.kind = MonitorEvent::Kind::alarm;
    a.alarm = s.alarms;
    a.estimate = estimate();
    events.push_back(a);
    s.in_alarm = true;
  }
  if (alarm || (s.opt.every > 0 && s.count % s.opt.every == 0)) {
    MonitorEvent e = ev;
    e.kind = MonitorEvent::Kind::estimate;
    e.alarm = s.alarms;
    e.estimate = alarm ? events.back().estimate : estimate();
    events.push_back(e);
  }
  return events;
}

WindowEstimate Monitor::estimate() const {
  const State& s = *st_;
  WindowEstimate w;
  w.sightings = s.filled;
  w.dof = 2 * static_cast<int>(s.filled);
  if (s.filled < 3) {
    w.notes.push_back("fewer than 3 sightings in the window: no estimate");
    return w;
  }
  const Eigen::MatrixXd I = Eigen::MatrixXd::Identity(s.u, s.u);
  const Eigen::MatrixXd G0 = (I + s.model.C0 * s.F).partialPivLu().solve(s.model.C0);
  w.chi2 = std::max(0.0, s.e2 - s.b.dot(G0 * s.b));
  w.correction = check_detail::correction_of(s.model, s.F, s.b, w.moved_most, w.notes);
  return w;
}

double Monitor::threshold() const {
  return st_->h;
}
double Monitor::statistic() const {
  return st_->S;
}
std::size_t Monitor::count() const {
  return st_->count;
}
std::size_t Monitor::alarms() const {
  return st_->alarms;
}
std::optional<std::size_t> Monitor::first_alarm() const {
  return st_->first_alarm;
}
std::size_t Monitor::window_size() const {
  return st_->filled;
}
std::size_t Monitor::state_bytes() const {
  const State& s = *st_;
  return s.ring.capacity() * sizeof(double) +
         static_cast<std::size_t>(s.F.size() + s.b.size()) * sizeof(double);
}
const MonitorOptions& Monitor::options() const {
  return st_->opt;
}

namespace {

nlohmann::ordered_json estimate_json(const WindowEstimate& w) {
  using oj = nlohmann::ordered_json;
  oj corr = oj::array();
  for (const CheckParameter& p : w.correction) corr.push_back(check_detail::parameter_json(p));
  oj j;
  j["window"] = w.sightings;
  j["chi2"] = w.chi2;
  j["dof"] = w.dof;
  j["correction"] = corr;
  j["moved_most"] = check_detail::moved_most_json(w.correction, w.moved_most);
  j["notes"] = w.notes;
  return j;
}

}  // namespace

nlohmann::ordered_json Monitor::to_json(const MonitorEvent& e) const {
  using oj = nlohmann::ordered_json;
  oj j;
  switch (e.kind) {
    case MonitorEvent::Kind::sighting:
      j["event"] = "sighting";
      break;
    case MonitorEvent::Kind::alarm:
      j["event"] = "alarm";
      break;
    case MonitorEvent::Kind::estimate:
      j["event"] = "estimate";
      break;
  }
  j["index"] = e.index;
  j["id"] = e.id;
  j["normalized2"] = e.normalized2;
  j["innovation2"] = e.innovation2;
  j["score"] = e.score;
  j["noise_scale"] = e.noise_scale;
  j["statistic"] = e.statistic;
  j["threshold"] = st_->h;
  if (e.kind != MonitorEvent::Kind::sighting) j["alarms"] = e.alarm;
  if (e.estimate) {
    const oj w = estimate_json(*e.estimate);
    for (auto it = w.begin(); it != w.end(); ++it) j[it.key()] = it.value();
  }
  return j;
}

nlohmann::ordered_json Monitor::summary() const {
  using oj = nlohmann::ordered_json;
  const State& s = *st_;
  oj j;
  j["event"] = "summary";
  j["verdict"] = s.alarms ? "alarm" : "holds";
  j["exit_status"] = s.alarms ? 3 : 0;
  j["sightings"] = s.count;
  j["alarms"] = s.alarms;
  j["first_alarm"] =
      s.first_alarm ? oj{{"index", *s.first_alarm}, {"id", s.first_alarm_id}} : oj(nullptr);
  j["detector"] = {{"kind", "cusum"},
                   {"increment", "score - 1 - k"},
                   {"noise_dof", std::isinf(s.nu0) ? oj(nullptr) : oj(s.nu0)},
                   {"k", s.opt.k},
                   {"arl0", s.opt.arl0},
                   {"threshold", s.h},
                   {"statistic", s.S},
                   {"in_alarm", s.in_alarm},
                   {"max_statistic", s.max_S}};
  j["mean_normalized2"] = s.count ? s.sum_d2 / static_cast<double>(s.count) : 0.0;
  j["mean_innovation2"] = s.count ? s.sum_i2 / static_cast<double>(s.count) : 0.0;
  j["noise_scale"] =
      std::isinf(s.nu0) ? 1.0 : (s.nu0 + s.sum_i2) / (s.nu0 + 2.0 * static_cast<double>(s.count));
  const WindowEstimate w = estimate();
  j["estimate"] = estimate_json(w);
  j["notes"] = s.model_notes;
  return j;
}

}  // namespace tcal
