// Accuracy of the default fine calibration when the user's noise figures
// are wrong (issue 17's benchmark; not a timing). Each campaign is
// simulated with the true noise (NoiseModel's defaults); the fit is told
// every figure ×0.2, ×1 or ×5, and runs with the noise scale estimated
// (the default) or taken as given (--given-noise). The figure is the RMS
// pointing error on 20 independent verification sightings, as a ratio to
// the true calibration's on the same sightings: median and RMS over the
// campaigns.
//
// Usage: bench_noise_misspecified [campaigns=200] [sightings=12]
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <vector>

#include "bench_support.hpp"
#include "tcal/angle.hpp"
#include "tcal/fine.hpp"
#include "tcal/pointing.hpp"
#include "tcal/simulate.hpp"

using namespace tcal;
using tcal::bench::rms_error;

namespace {

struct Scenario {
  const char* name;
  int targets;
  double max_el;
  bool axis_errors, false_target;
};

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[v.size() / 2];
}
}  // namespace

int main(int argc, char** argv) {
  const int campaigns = argc > 1 ? std::atoi(argv[1]) : 200;
  const int n = argc > 2 ? std::atoi(argv[2]) : 12;
  const Scenario scenarios[] = {
      {"one target at the horizon", 1, 0.5, false, false},
      {"a false target (0.8 deg)", 2, 10.0, false, true},
      {"axis errors (3')", 3, 60.0, true, false},
  };
  fmt::print("{} campaigns x {} sightings (+20 verification), ratio to the true calibration's "
             "error: median / RMS\n",
             campaigns, n);
  fmt::print("{:<28} {:>8} {:>22} {:>22}\n", "scenario", "told", "estimated (default)",
             "given (--given-noise)");
  for (const auto& sc : scenarios) {
    for (double f : {0.2, 1.0, 5.0}) {
      std::mt19937_64 rng(42);
      std::vector<double> est, giv;
      double e2 = 0, g2 = 0, t2 = 0;
      for (int c = 0; c < campaigns; ++c) {
        Calibration truth;
        std::uniform_real_distribution<double> u(-1, 1);
        truth.T_i_t = euler_to_matrix({deg_to_rad(2 * u(rng)), deg_to_rad(0.5 * u(rng)),
                                       deg_to_rad(0.5 * u(rng))});
        if (sc.axis_errors)
          for (MountTerm t : {MountTerm::IE, MountTerm::CA, MountTerm::NPAE, MountTerm::TF})
            truth.mount[t] = 3 * deg_to_rad(1.0 / 60) * u(rng);
        const int m = sc.axis_errors ? 3 * n : n;
        auto poses = field_poses(rng, m, 360 * (u(rng) + 1) / 2, 2.5, sc.targets, sc.max_el);
        auto vposes = field_poses(rng, 20, poses[0].target_n.az_deg, 2.5, sc.targets, sc.max_el);
        std::vector<Sighting> s, v;
        for (int k = 0; k < m; ++k) s.push_back(simulate_sighting(truth, poses[k], NoiseModel{}, rng, "s"));
        for (const auto& p : vposes) v.push_back(simulate_sighting(truth, p, NoiseModel{}, rng, "v"));
        if (sc.false_target) s[m / 2].target_n->az_deg += 0.8;
        FineOptions o;
        o.terms = TermSelection::automatic;
        o.noise = NoiseModel{}.scaled(f, f);
        FineOptions g = o;
        g.estimate_noise = false;
        const double et = rms_error(truth, v, vposes);
        auto run = [&](const FineOptions& opt, std::vector<double>& ratios, double& sum2,
                       const char* label) {
          try {
            const double e = rms_error(fine_calibrate(s, opt).calibration, v, vposes);
            ratios.push_back(e / et);
            sum2 += e * e;
          } catch (const std::exception& ex) {  // refused: counted as infinitely worse
            if (std::getenv("TCAL_BENCH_VERBOSE")) fmt::print(stderr, "{}: {}\n", label, ex.what());
            ratios.push_back(INFINITY);
          }
        };
        t2 += et * et;
        run(o, est, e2, "estimated");
        run(g, giv, g2, "given");
      }
      fmt::print("{:<28} {:>7.1f}x {:>12.3f} / {:>7.3f} {:>12.3f} / {:>7.3f}\n", sc.name, f,
                 median(est), std::sqrt(e2 / t2), median(giv), std::sqrt(g2 / t2));
    }
  }
  return 0;
}
