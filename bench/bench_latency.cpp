// Accuracy of the fine calibration on simulated drives with an INS-to-
// turntable latency (issue 12's benchmark; not a timing). Each drive is a
// continuous track (simulate_track): yaw rates swinging to ±10°/s, pitch and
// roll a few degrees, three landmarks in turn, every error a Gauss–Markov
// process of 0.5 s (successive sightings share their errors). For each
// latency, `fine_calibrate` with tcal fine's defaults (maximum likelihood,
// robust, mount terms automatic, latency estimated from the INS rates) and
// with the latency ignored (fixed at 0, what a tool without the block
// does); the RMS pointing error on an independent verification track
// (display at the calibration's latency, as `tcal verify` applies it)
// against the true calibration's, the latency error and its z = error/σ.
//
// Usage: bench_latency [drives=10] [rate_hz=20] [duration_s=120]
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <vector>

#include "bench_support.hpp"
#include "tcal/angle.hpp"
#include "tcal/fine.hpp"
#include "tcal/simulate.hpp"

using namespace tcal;

namespace {

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? 0.0 : v[v.size() / 2];
}

}  // namespace

int main(int argc, char** argv) {
  const int drives = argc > 1 ? std::atoi(argv[1]) : 10;
  const double rate_hz = argc > 2 ? std::atof(argv[2]) : 20.0;
  const double duration_s = argc > 3 ? std::atof(argv[3]) : 120.0;
  fmt::print("{} drives of {:g} s at {:g} Hz (+ a 60 s verification track each), default noise "
             "model, errors Gauss-Markov 0.5 s\n",
             drives, duration_s, rate_hz);
  fmt::print("{:>8} {:<16} {:>10} {:>10} {:>10} {:>12} {:>12} {:>8}\n", "latency", "fit",
             "true RMS°", "fit RMS°", "fit/true", "|err| ms", "sigma ms", "rms z");
  for (double latency : {0.010, 0.030, 0.050}) {
    for (bool ignore : {false, true}) {
      std::vector<double> ratios, errs, sigmas;
      double t2 = 0, f2 = 0, z2 = 0;
      int used = 0;
      for (int d = 0; d < drives; ++d) {
        std::mt19937_64 rng(4000 + d);
        Calibration truth;
        truth.T_i_t = euler_to_matrix({deg_to_rad(-1.088), deg_to_rad(0.186), deg_to_rad(-0.051)});
        TrackConfig c;
        c.duration_s = duration_s;
        c.rate_hz = rate_hz;
        c.latency_s = latency;
        const std::vector<Sighting> s = simulate_track(truth, c, rng);
        TrackConfig v = c;
        v.duration_s = 60.0;
        v.start_heading_deg = 210.0;
        std::vector<TruePose> vposes;
        const std::vector<Sighting> ver = simulate_track(truth, v, rng, &vposes);
        FineOptions o;
        o.terms = TermSelection::automatic;
        if (ignore) o.latency_s = 0.0;
        try {
          const FineResult r = fine_calibrate(s, o);
          Calibration true_cal = truth;
          true_cal.latency_s = latency;
          const double et = bench::rms_error(true_cal, ver, vposes);
          const double ef = bench::rms_error(r.calibration, ver, vposes);
          t2 += et * et;
          f2 += ef * ef;
          ratios.push_back(ef / et);
          errs.push_back(1e3 * std::abs(r.calibration.latency_s - latency));
          if (r.calibration.latency_sigma_s) {
            sigmas.push_back(1e3 * *r.calibration.latency_sigma_s);
            z2 += std::pow((r.calibration.latency_s - latency) / *r.calibration.latency_sigma_s, 2);
          }
          ++used;
        } catch (const std::exception& e) {
          fmt::print("  drive {}: {}\n", d, e.what());
        }
      }
      if (used == 0) continue;
      fmt::print("{:>6.0f}ms {:<16} {:>10.5f} {:>10.5f} {:>10.3f} {:>12.2f} {:>12} {:>8}   "
                 "(median ratio {:.3f}, {} drives)\n",
                 1e3 * latency, ignore ? "latency ignored" : "default", std::sqrt(t2 / used),
                 std::sqrt(f2 / used), std::sqrt(f2 / t2), median(errs),
                 sigmas.empty() ? "-" : fmt::format("{:.2f}", median(sigmas)),
                 sigmas.empty() ? "-" : fmt::format("{:.2f}", std::sqrt(z2 / sigmas.size())),
                 median(ratios), used);
    }
  }
  return 0;
}
