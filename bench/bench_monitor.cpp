// bench_monitor: `tcal monitor`'s CUSUM on simulated 20 Hz tracks (issue 29
// part 3, bench/README.md): the false-alarm rate / in-control ARL on null
// tracks, the 3-hour track with a 0.05° step after 2 hours, the detection
// delay per step size, and the process's memory over an endless stream.
//
// Usage: bench_monitor [CALIBRATIONS=10] [SEED=1] [K=1] (K: sections 2 and 3)
//
// Each calibration: the default simulated campaign (40 sightings) fitted by
// `tcal fine`'s defaults, written and read back as a file. Tracks: the
// default TrackConfig at 20 Hz with white noise (the CUSUM assumes
// independent sightings), no latency, the campaign's noise figures.
//
// Conventions: degrees at the interface; a rotation step δ about t's axis a
// is T_now = exp([δ e_a]×) T_i_t; an IE step adds to the elevation index.
#include <fmt/format.h>
#include <sys/resource.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "tcal/angle.hpp"
#include "tcal/calibration_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/campaign.hpp"
#include "tcal/check.hpp"
#include "tcal/fine.hpp"
#include "tcal/monitor.hpp"
#include "tcal/simulate.hpp"

using namespace tcal;

namespace {

struct Stored {
  Calibration cal;
  StoredUncertainty u;
};

CampaignConfig config() {
  CampaignConfig c = read_campaign_config(std::nullopt);
  c.sightings = 40;
  c.verification = 3;
  return c;
}

Stored calibrate(const CampaignConfig& cfg, unsigned seed) {
  const Campaign c = simulate_campaign(cfg, seed);
  FineOptions fo;
  fo.noise = cfg.noise;
  fo.terms = TermSelection::none;
  const auto& s = c.calibration.sightings;
  const FineResult r = fine_calibrate(s, fo);
  const std::string text = calibration_to_json(fine_calibration_file(
      r, fo, s.size(), Provenance{"fine", "bench", "", "2026-12-22T00:00:00Z"}));
  Stored out{parse_calibration(text, "bench.json"), {}};
  out.u = stored_uncertainty(out.cal, "bench.json", text);
  return out;
}

std::vector<Sighting> track(const Calibration& truth, const NoiseModel& noise, double seconds,
                            std::mt19937_64& rng) {
  TrackConfig tc;
  tc.duration_s = seconds;
  tc.rate_hz = 20.0;
  tc.latency_s = 0.0;
  tc.correlation_time_s = 0.0;
  tc.noise = noise;
  return simulate_track(truth, tc, rng);
}

Eigen::Matrix3d rotation_deg(const Eigen::Vector3d& d_deg) {
  const Eigen::Vector3d d = d_deg * deg_to_rad(1.0);
  return Eigen::AngleAxisd(d.norm(), d.normalized()).toRotationMatrix();
}

long max_rss_kb() {
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  return ru.ru_maxrss;
}

/// The innovation² of every sighting of `s` (what the CUSUM sums).
void d2_stream(Monitor& m, const std::vector<Sighting>& s, std::vector<double>& out) {
  for (const Sighting& x : s) out.push_back(m.feed(x)[0].score);
}

/// Alarms and run lengths of the CUSUM (restarted at 0 after each alarm)
/// on `d2` at threshold h and reference k.
void runs(const std::vector<double>& d2, double h, double k, std::size_t& alarms,
          std::size_t& sightings) {
  double S = 0;
  for (double d : d2) {
    S = std::max(0.0, S + d - 1.0 - k);
    ++sightings;
    if (S > h) ++alarms, S = 0;
  }
}

}  // namespace

int main(int argc, char** argv) {
  const int ncal = argc > 1 ? std::atoi(argv[1]) : 10;
  const unsigned seed = argc > 2 ? static_cast<unsigned>(std::atoi(argv[2])) : 1u;
  MonitorOptions mo;
  if (argc > 3) mo.k = std::atof(argv[3]);
  const CampaignConfig cfg = config();
  std::vector<Stored> cals;
  for (int i = 0; i < ncal; ++i)
    cals.push_back(calibrate(cfg, seed * 1000 + static_cast<unsigned>(i)));

  // 1. In-control ARL: the CUSUM's recursion on the d² of null tracks (50 000
  //    sightings per calibration), at the h of ARL₀ 10³ and 10⁴; and on
  //    Exp(1) draws (the d²/2 the threshold assumes).
  fmt::print("# 1. in-control ARL, k = 1: {} calibrations x 50000 null sightings (20 Hz, white)\n",
             ncal);
  std::vector<double> d2;
  double mean_d2 = 0;
  for (int i = 0; i < ncal; ++i) {
    Monitor m(cals[static_cast<std::size_t>(i)].cal, cals[static_cast<std::size_t>(i)].u);
    std::mt19937_64 rng(seed * 7919 + static_cast<unsigned>(i));
    d2_stream(m, track(cfg.truth, cfg.noise, 2500.0, rng), d2);
  }
  for (double d : d2) mean_d2 += d;
  mean_d2 /= static_cast<double>(d2.size());
  fmt::print("mean score over the null sightings: {:.3f} (1 when exact)\n", mean_d2);
  std::mt19937_64 erng(seed);
  std::exponential_distribution<double> E(1.0);
  std::vector<double> ideal(d2.size());
  for (double& x : ideal) x = E(erng);
  fmt::print("{:>8} {:>8} {:>14} {:>14} {:>14}\n", "ARL0", "h", "ARL tracks", "ARL Exp(1)",
             "alarms tracks");
  for (double arl0 : {1e3, 1e4}) {
    const double h = cusum_threshold(arl0, 1.0);
    std::size_t a = 0, n = 0, ai = 0, ni = 0;
    runs(d2, h, 1.0, a, n);
    runs(ideal, h, 1.0, ai, ni);
    fmt::print("{:>8.0e} {:>8.3f} {:>14.0f} {:>14.0f} {:>14}\n", arl0, h,
               a ? static_cast<double>(n) / a : INFINITY,
               ai ? static_cast<double>(ni) / ai : INFINITY, a);
  }

  // 2. The case: a 3-hour track at 20 Hz (216 000 sightings) per
  //    calibration, a 0.05° rot_z step after 2 hours; the same track without
  //    it; default options (ARL₀ 10⁷, k = 1, window 600). The track is made
  //    and fed in 10-minute pieces, so the process's memory is the
  //    monitor's: its peak RSS after each hour.
  fmt::print("\n# 2. 3-hour tracks at 20 Hz, 0.05 deg rot_z step after 2 h, ARL0 1e7, k = {}\n",
             mo.k);
  int false_null = 0, false_before = 0, detected = 0;
  std::vector<double> delays;
  std::vector<long> rss;
  for (int i = 0; i < ncal; ++i) {
    const Stored& st = cals[static_cast<std::size_t>(i)];
    Calibration moved = cfg.truth;
    moved.T_i_t = rotation_deg({0, 0, 0.05}) * moved.T_i_t;
    Monitor null(st.cal, st.u, mo), step(st.cal, st.u, mo);
    std::mt19937_64 rng(seed * 104729 + static_cast<unsigned>(i));
    std::size_t first = 0;
    for (int piece = 0; piece < 18; ++piece) {
      const std::vector<Sighting> a = track(cfg.truth, cfg.noise, 600.0, rng);
      for (const Sighting& x : a) null.feed(x);
      const bool after = piece >= 12;
      const std::vector<Sighting> b = after ? track(moved, cfg.noise, 600.0, rng) : a;
      for (const Sighting& x : b)
        for (const MonitorEvent& e : step.feed(x))
          if (e.kind == MonitorEvent::Kind::alarm && !first) first = e.index;
      if (i == 0 && piece % 6 == 5) rss.push_back(max_rss_kb());
    }
    const std::size_t step_at = 12 * 12000;
    false_null += null.alarms() > 0;
    if (first && first <= step_at) {
      ++false_before;
    } else if (first) {
      ++detected;
      delays.push_back(static_cast<double>(first - step_at));
    }
  }
  std::sort(delays.begin(), delays.end());
  fmt::print("null tracks with an alarm: {} of {}; step tracks alarmed before the step: {}\n",
             false_null, ncal, false_before);
  fmt::print("detected: {} of {}; delay (sightings after the step) median {:.0f}, max {:.0f}\n",
             detected, ncal - false_before, delays.empty() ? NAN : delays[delays.size() / 2],
             delays.empty() ? NAN : delays.back());
  fmt::print("peak RSS after 1 h, 2 h, 3 h of the first track: {} kB, {} kB, {} kB\n",
             rss.size() > 0 ? rss[0] : 0, rss.size() > 1 ? rss[1] : 0, rss.size() > 2 ? rss[2] : 0);

  // 3. Detection delay per step size (ARL₀ 10⁷, k = 1): 2000 in-control
  //    sightings, then the step; up to 20 000 sightings after it.
  fmt::print("\n# 3. detection delay per step (sightings at 20 Hz), ARL0 1e7, k = {}\n", mo.k);
  fmt::print("{:>6} {:>8} {:>10} {:>10} {:>10}\n", "param", "step", "detected", "median", "max");
  for (const char* par : {"rot_z", "rot_x", "IE"}) {
    for (double stepdeg : {0.01, 0.02, 0.05, 0.1, 0.2}) {
      Calibration moved = cfg.truth;
      if (std::string(par) == "rot_z") moved.T_i_t = rotation_deg({0, 0, stepdeg}) * moved.T_i_t;
      if (std::string(par) == "rot_x") moved.T_i_t = rotation_deg({stepdeg, 0, 0}) * moved.T_i_t;
      if (std::string(par) == "IE") moved.mount[MountTerm::IE] += deg_to_rad(stepdeg);
      std::vector<double> del;
      int det = 0, tried = 0;
      for (int i = 0; i < ncal; ++i) {
        const Stored& st = cals[static_cast<std::size_t>(i)];
        Monitor m(st.cal, st.u, mo);
        std::mt19937_64 rng(seed * 15485863 + static_cast<unsigned>(i));
        const std::vector<Sighting> a = track(cfg.truth, cfg.noise, 100.0, rng);
        for (const Sighting& x : a) m.feed(x);
        if (m.alarms()) continue;
        ++tried;
        const std::vector<Sighting> b = track(moved, cfg.noise, 1000.0, rng);
        for (std::size_t j = 0; j < b.size(); ++j)
          if (m.feed(b[j]).size() > 1 && m.alarms()) {
            ++det;
            del.push_back(static_cast<double>(j + 1));
            break;
          }
      }
      std::sort(del.begin(), del.end());
      fmt::print("{:>6} {:>8.2f} {:>7}/{:<2} {:>10.0f} {:>10.0f}\n", par, stepdeg, det, tried,
                 del.empty() ? NAN : del[del.size() / 2], del.empty() ? NAN : del.back());
    }
  }
  return 0;
}
