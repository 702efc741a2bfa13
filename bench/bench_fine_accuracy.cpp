// Accuracy study of the fine calibration methods on simulated campaigns
// (issue 4's benchmark; not a timing). For each campaign: calibrate from
// the sightings with eq. 11 (first three sightings) and the default method,
// then measure the RMS pointing error on independent verification sightings,
// and its ratio to the error the true calibration makes on the same data.
//
// Usage: bench_fine_accuracy [campaigns=200] [sightings=12]
#include <fmt/format.h>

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
  bool axis_errors;
  TermSelection terms;
};
}  // namespace

int main(int argc, char** argv) {
  const int campaigns = argc > 1 ? std::atoi(argv[1]) : 200;
  const int n = argc > 2 ? std::atoi(argv[2]) : 12;
  const Scenario scenarios[] = {
      {"one target near the horizon (paper)", 1, 0.5, false, TermSelection::automatic},
      {"three targets up to 20 deg", 3, 20.0, false, TermSelection::automatic},
      {"axis errors, terms auto", 3, 60.0, true, TermSelection::automatic},
      {"axis errors, terms none", 3, 60.0, true, TermSelection::none},
  };
  fmt::print("{} campaigns x {} sightings (+20 verification sightings each), default noise model\n",
             campaigns, n);
  fmt::print("{:<38} {:>12} {:>12} {:>12} {:>10} {:>10}\n", "scenario", "truth RMS°", "eq11 RMS°",
             "default RMS°", "eq11/true", "dflt/true");
  for (const auto& sc : scenarios) {
    std::mt19937_64 rng(42);
    double t2 = 0, p2 = 0, d2 = 0;
    int used = 0;
    for (int c = 0; c < campaigns; ++c) {
      Calibration truth;
      std::uniform_real_distribution<double> u(-1, 1);
      truth.T_i_t = euler_to_matrix({deg_to_rad(2 * u(rng)), deg_to_rad(0.5 * u(rng)),
                                     deg_to_rad(0.5 * u(rng))});
      if (sc.axis_errors) {
        const double am = deg_to_rad(1.0 / 60);
        truth.mount[MountTerm::IE] = 3 * am * u(rng);
        truth.mount[MountTerm::CA] = 3 * am * u(rng);
        truth.mount[MountTerm::NPAE] = 3 * am * u(rng);
        truth.mount[MountTerm::TF] = 3 * am * u(rng);
      }
      auto poses = field_poses(rng, n, 360 * (u(rng) + 1) / 2, 2.5, sc.targets, sc.max_el);
      auto vposes = field_poses(rng, 20, poses[0].target_n.az_deg, 2.5, sc.targets, sc.max_el);
      std::vector<Sighting> s, v;
      for (int k = 0; k < n; ++k) s.push_back(simulate_sighting(truth, poses[k], NoiseModel{}, rng, "s"));
      for (const auto& p : vposes) v.push_back(simulate_sighting(truth, p, NoiseModel{}, rng, "v"));
      FineOptions paper;
      paper.method = FineMethod::paper;
      FineOptions dflt;
      dflt.terms = sc.terms;
      try {
        const FineResult rp = fine_calibrate({s[0], s[n / 3], s[2 * n / 3]}, paper);
        const FineResult rd = fine_calibrate(s, dflt);
        const double et = rms_error(truth, v, vposes);
        t2 += et * et;
        p2 += std::pow(rms_error(rp.calibration, v, vposes), 2);
        d2 += std::pow(rms_error(rd.calibration, v, vposes), 2);
        ++used;
      } catch (const std::exception&) {
        // eq. 11 refuses coplanar triples; such campaigns are left out of all columns.
      }
    }
    const double t = std::sqrt(t2 / used), p = std::sqrt(p2 / used), d = std::sqrt(d2 / used);
    fmt::print("{:<38} {:>12.5f} {:>12.5f} {:>12.5f} {:>10.2f} {:>10.2f}   ({} campaigns)\n",
               sc.name, t, p, d, p / t, d / t, used);
  }
  return 0;
}
