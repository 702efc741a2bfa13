// tcal monitor (monitor.hpp, issue 29 part 3): the CUSUM's ARL against a
// Monte Carlo of its own recursion, check()'s residual per sighting, the
// window's add/remove sums against a fresh fit of the same sightings, no
// alarm on a seeded null track, a 0.05° step in rot_z or IE detected within
// the documented delay and recovered by the window, and the state's size
// independent of the stream's length.
//
// Conventions: degrees at the interface, rotation steps δθ in frame t with
// T = exp([δθ]×) T̂ (parameter_block.hpp).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>
#include <random>
#include <string>

#include "tcal/angle.hpp"
#include "tcal/calibration_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/campaign.hpp"
#include "tcal/check.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/monitor.hpp"
#include "tcal/simulate.hpp"

using namespace tcal;

namespace {

struct Stored {
  Calibration cal;
  StoredUncertainty u;
};
/// A 40-sighting calibration as `tcal fine` writes it, read back.
Stored calibrate(const CampaignConfig& cfg, unsigned seed) {
  const Campaign c = simulate_campaign(cfg, seed);
  FineOptions fo;
  fo.noise = cfg.noise;
  fo.terms = TermSelection::none;
  const auto& s = c.calibration.sightings;
  const FineResult r = fine_calibrate(s, fo);
  const std::string text = calibration_to_json(fine_calibration_file(
      r, fo, s.size(), Provenance{"fine", "test", "", "2026-12-22T00:00:00Z"}));
  Stored out{parse_calibration(text, "test.json"), {}};
  out.u = stored_uncertainty(out.cal, "test.json", text);
  return out;
}

CampaignConfig config() {
  CampaignConfig c = read_campaign_config(std::nullopt);
  c.sightings = 40;
  c.verification = 3;
  return c;
}

/// A track of `seconds` at 20 Hz by the system `truth`, white noise (the
/// CUSUM's sightings are independent), no latency.
std::vector<Sighting> track(const Calibration& truth, const NoiseModel& noise, double seconds,
                            unsigned seed) {
  TrackConfig tc;
  tc.duration_s = seconds;
  tc.rate_hz = 20.0;
  tc.latency_s = 0.0;
  tc.correlation_time_s = 0.0;
  tc.noise = noise;
  std::mt19937_64 rng(seed);
  return simulate_track(truth, tc, rng);
}

Eigen::Matrix3d rotation_deg(const Eigen::Vector3d& d_deg) {
  const Eigen::Vector3d d = d_deg * deg_to_rad(1.0);
  return Eigen::AngleAxisd(d.norm(), d.normalized()).toRotationMatrix();
}
Eigen::Vector3d rotation_between_deg(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  const Eigen::AngleAxisd aa(A * B.transpose());
  return rad_to_deg(aa.angle()) * aa.axis();
}
const CheckParameter& param(const WindowEstimate& w, const std::string& name) {
  for (const auto& p : w.correction)
    if (p.name == name) return p;
  throw std::logic_error("no parameter " + name);
}

/// Feeds `s` from `from` on; returns the index of the first alarm at or
/// after sighting `after` (1-based), 0 for none.
std::size_t feed_all(Monitor& m, const std::vector<Sighting>& s, std::size_t after = 0) {
  std::size_t first = 0;
  for (const Sighting& x : s)
    for (const MonitorEvent& e : m.feed(x))
      if (e.kind == MonitorEvent::Kind::alarm && !first && e.index >= after) first = e.index;
  return first;
}

}  // namespace

TEST(Monitor, CusumArlMatchesItsRecursion) {
  // The Markov chain's ARL against the CUSUM run on Exp(1) draws (d²/2 of
  // χ²₂ sightings): 4000 runs, the mean within 4 % (its standard error is
  // about 1.6 %).
  const double k = 0.5;
  const double h = cusum_threshold(300.0, k);
  EXPECT_NEAR(cusum_arl(h, k), 300.0, 1.0);
  std::mt19937_64 rng(3);
  std::exponential_distribution<double> E(1.0);
  double total = 0;
  const int runs = 4000;
  for (int r = 0; r < runs; ++r) {
    double S = 0;
    long n = 0;
    do {
      S = std::max(0.0, S + E(rng) - 1.0 - k);
      ++n;
    } while (S <= h);
    total += static_cast<double>(n);
  }
  EXPECT_NEAR(total / runs / 300.0, 1.0, 0.04);
  // Larger ARL₀, larger h; a larger k, a smaller h.
  EXPECT_GT(cusum_threshold(1e6, k), cusum_threshold(1e4, k));
  EXPECT_LT(cusum_threshold(1e4, 1.0), cusum_threshold(1e4, 0.5));
}

TEST(Monitor, ResidualIsCheckOfTheSighting) {
  const CampaignConfig cfg = config();
  const Stored st = calibrate(cfg, 31);
  const std::vector<Sighting> s = track(cfg.truth, cfg.noise, 1.0, 32);
  const CheckResult r = check_calibration(st.cal, st.u, s);
  Monitor m(st.cal, st.u);
  for (std::size_t i = 0; i < s.size(); ++i) {
    const auto ev = m.feed(s[i]);
    ASSERT_FALSE(ev.empty());
    EXPECT_EQ(ev[0].kind, MonitorEvent::Kind::sighting);
    EXPECT_NEAR(ev[0].normalized2, r.normalized2[i], 1e-9 * (1 + r.normalized2[i]));
    // The first innovation is against the prior alone: d² itself.
    if (i == 0) {
      EXPECT_NEAR(ev[0].innovation2, ev[0].normalized2, 1e-9 * (1 + r.normalized2[0]));
    }
  }
  // The window over all of them is check()'s correction.
  const WindowEstimate w = m.estimate();
  ASSERT_EQ(w.correction.size(), r.correction.size());
  EXPECT_NEAR(w.chi2, r.chi2, 1e-8 * r.chi2);
  for (std::size_t i = 0; i < w.correction.size(); ++i)
    EXPECT_NEAR(w.correction[i].moved, r.correction[i].moved,
                1e-9 + 1e-7 * std::abs(r.correction[i].moved));
}

TEST(Monitor, NullScoresAreExponential) {
  // On a null track the CUSUM's increments (score) are Exp(1): mean 1 and
  // P(score > 3) = e⁻³, over 12 000 sightings, within 4σ of their sampling
  // error; d² itself runs high (the stored error and noise scale shared).
  const CampaignConfig cfg = config();
  const Stored st = calibrate(cfg, 81);
  const std::vector<Sighting> s = track(cfg.truth, cfg.noise, 600.0, 82);
  Monitor m(st.cal, st.u);
  double sum = 0;
  int over = 0;
  for (const Sighting& x : s) {
    const double sc = m.feed(x)[0].score;
    sum += sc;
    over += sc > 3.0;
  }
  const double n = static_cast<double>(s.size());
  EXPECT_NEAR(sum / n, 1.0, 4.0 / std::sqrt(n));
  const double p = std::exp(-3.0);
  EXPECT_NEAR(over / n, p, 4.0 * std::sqrt(p * (1 - p) / n));
}

TEST(Monitor, SlidingWindowEqualsFreshFitAndStaysBounded) {
  const CampaignConfig cfg = config();
  const Stored st = calibrate(cfg, 41);
  const std::vector<Sighting> s = track(cfg.truth, cfg.noise, 40.0, 42);  // 800
  MonitorOptions mo;
  mo.window = 150;
  Monitor m(st.cal, st.u, mo);
  const std::size_t bytes = m.state_bytes();
  for (std::size_t i = 0; i < s.size(); ++i) {
    m.feed(s[i]);
    ASSERT_LE(m.window_size(), mo.window);
    ASSERT_EQ(m.state_bytes(), bytes);
  }
  EXPECT_EQ(m.window_size(), mo.window);
  EXPECT_EQ(m.count(), s.size());
  Monitor fresh(st.cal, st.u, mo);
  for (std::size_t i = s.size() - mo.window; i < s.size(); ++i) fresh.feed(s[i]);
  const WindowEstimate a = m.estimate(), b = fresh.estimate();
  ASSERT_EQ(a.correction.size(), b.correction.size());
  EXPECT_NEAR(a.chi2, b.chi2, 1e-7 * b.chi2);
  for (std::size_t i = 0; i < a.correction.size(); ++i) {
    EXPECT_NEAR(a.correction[i].moved, b.correction[i].moved, 1e-6 * b.correction[i].sigma);
    EXPECT_NEAR(a.correction[i].sigma, b.correction[i].sigma, 1e-9 * b.correction[i].sigma);
  }
}

TEST(Monitor, RefusesBadOptionsAndInput) {
  const CampaignConfig cfg = config();
  const Stored st = calibrate(cfg, 51);
  MonitorOptions mo;
  mo.window = 2;
  EXPECT_THROW(Monitor(st.cal, st.u, mo), InputError);
  mo = {};
  mo.arl0 = 1.0;
  EXPECT_THROW(Monitor(st.cal, st.u, mo), InputError);
  mo = {};
  mo.k = -0.1;
  EXPECT_THROW(Monitor(st.cal, st.u, mo), InputError);
  Calibration coarse = st.cal;
  coarse.kind = CalibrationKind::coarse;
  EXPECT_THROW(Monitor(coarse, st.u), InputError);
  Monitor m(st.cal, st.u);
  Sighting bare;
  bare.id = "x";
  EXPECT_THROW(m.feed(bare), InputError);
}

namespace {

/// A track of 20 min at 20 Hz with the truth moved by `move` after 10 min:
/// the first alarm, and the window's estimate once it holds only sightings
/// after the step.
struct StepRun {
  std::size_t step_at = 0, first_alarm = 0, null_alarms = 0;
  WindowEstimate after;
  Calibration moved;
  Stored stored;
};
StepRun step_run(const std::function<void(Calibration&)>& move, unsigned seed) {
  const CampaignConfig cfg = config();
  StepRun out;
  out.stored = calibrate(cfg, seed);
  std::vector<Sighting> before = track(cfg.truth, cfg.noise, 1200.0, seed + 1);
  out.moved = cfg.truth;
  move(out.moved);
  const std::vector<Sighting> after = track(out.moved, cfg.noise, 1200.0, seed + 2);
  out.step_at = before.size() / 2;
  MonitorOptions mo;
  mo.window = 600;
  mo.every = 600;
  // The same track without the step: no alarm.
  {
    Monitor null(out.stored.cal, out.stored.u, mo);
    feed_all(null, before);
    out.null_alarms = null.alarms();
  }
  Monitor m(out.stored.cal, out.stored.u, mo);
  for (std::size_t i = 0; i < before.size(); ++i) {
    const Sighting& x = i < out.step_at ? before[i] : after[i];
    for (const MonitorEvent& e : m.feed(x)) {
      if (e.kind == MonitorEvent::Kind::alarm && !out.first_alarm) out.first_alarm = e.index;
      if (e.kind == MonitorEvent::Kind::estimate && e.index == out.step_at + mo.window)
        out.after = *e.estimate;
    }
  }
  return out;
}

}  // namespace

TEST(Monitor, StepInRotZDetectedAndRecovered) {
  // 0.05° about t's z axis after 10 min of a 20-min track: no false alarm
  // before it (nor on the same track without it), an alarm within 20
  // sightings (1 s; docs/in-service.md), and the window of the 600
  // sightings after it estimates the step within 3σ of the sightings alone.
  const StepRun r = step_run(
      [](Calibration& c) {
        c.T_i_t = rotation_deg({0, 0, 0.05}) * c.T_i_t;
      },
      61);
  EXPECT_EQ(r.null_alarms, 0u);
  ASSERT_GT(r.first_alarm, r.step_at);
  EXPECT_LE(r.first_alarm - r.step_at, 20u);
  ASSERT_EQ(r.after.sightings, 600u);
  const Eigen::Vector3d actual = rotation_between_deg(r.moved.T_i_t, r.stored.cal.T_i_t);
  const CheckParameter& z = param(r.after, "rot_z");
  ASSERT_TRUE(z.step);
  EXPECT_NEAR(*z.step, actual[2], 3 * *z.step_data_sigma);
  EXPECT_NEAR(*z.step, 0.05, 3 * *z.step_sigma);
  ASSERT_TRUE(r.after.moved_most);
  EXPECT_EQ(r.after.correction[*r.after.moved_most].name, "rot_z");
}

TEST(Monitor, StepInElevationIndexDetectedAndRecovered) {
  const StepRun r =
      step_run([](Calibration& c) { c.mount[MountTerm::IE] += deg_to_rad(0.05); }, 71);
  EXPECT_EQ(r.null_alarms, 0u);
  ASSERT_GT(r.first_alarm, r.step_at);
  EXPECT_LE(r.first_alarm - r.step_at, 20u);
  const CheckParameter& ie = param(r.after, "IE");
  ASSERT_TRUE(ie.step);
  EXPECT_NEAR(*ie.step, 0.05, 3 * *ie.step_data_sigma);
  ASSERT_TRUE(r.after.moved_most);
  EXPECT_EQ(r.after.correction[*r.after.moved_most].name, "IE");
}
