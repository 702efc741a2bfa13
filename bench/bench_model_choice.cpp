// Model choice on simulated campaigns nobody tuned for (issue 24): how well
// the default's choice of terms points at verification sightings it was not
// fitted to, against the true calibration on the same sightings. Not a
// timing.
//
// Each scenario draws `campaigns` campaigns (fixed seed): a random T_i_t
// (heading offset ±2°, pitch and roll ±0.5°), the scenario's true mount
// terms, sightings of targets spread in azimuth at elevations uniform in
// the scenario's range, the vehicle turned to random headings and tilted
// ±2.5°, and as many verification sightings drawn alike. The noise of the
// simulation is the default profile's times the scenario's factor; the fit
// is always told the default profile (the user's guess), so the ×0.2 and ×5
// scenarios test that no result depends on guessing the noise right.
//
// Printed per scenario: the RMS verification error of the truth and of each
// method, and each method's ratio to the truth (RMS over campaigns), and
// how often the default chose each term.
//
// Usage: bench_model_choice [campaigns=100]   (TCAL_BENCH_LOG=1: the first
// campaign's selection log of each scenario on stderr)
#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "bench_support.hpp"
#include "tcal/angle.hpp"
#include "tcal/fine.hpp"
#include "tcal/simulate.hpp"

using namespace tcal;
using tcal::bench::rms_error;

namespace {

struct Scenario {
  const char* name;
  int sightings;
  double el_lo_deg, el_hi_deg;
  std::map<MountTerm, double> truth_deg;  // the true terms
  double noise_factor;                    // simulation noise ÷ the profile the fit is told
};

std::vector<TruePose> poses(std::mt19937_64& rng, int n, double el_lo, double el_hi) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<TruePose> out;
  for (int k = 0; k < n; ++k) {
    TruePose p;
    p.attitude = {360 * u(rng), 2.5 * (2 * u(rng) - 1), 2.5 * (2 * u(rng) - 1)};
    p.target_n = {360 * u(rng), el_lo + (el_hi - el_lo) * u(rng)};
    out.push_back(p);
  }
  return out;
}

std::string chosen(const FineResult& r) {
  std::string s;
  for (int t = 0; t < kMountTermCount; ++t)
    if (r.terms_fitted[t]) {
      if (!s.empty()) s += ',';
      s += mount_term_name(static_cast<MountTerm>(t));
    }
  return s.empty() ? "none" : s;
}

}  // namespace

int main(int argc, char** argv) {
  const int campaigns = argc > 1 ? std::atoi(argv[1]) : 100;
  using enum MountTerm;
  const std::vector<Scenario> scenarios = {
      {"axis errors IE .05 CA .03 NPAE .02, 5-70 deg", 30, 5, 70,
       {{IE, 0.05}, {CA, 0.03}, {NPAE, 0.02}}, 1.0},
      {"no mount errors, 5-70 deg", 30, 5, 70, {}, 1.0},
      {"IE .03 CA .02 TF .02, 2-60 deg", 30, 2, 60, {{IE, 0.03}, {CA, 0.02}, {TF, 0.02}}, 1.0},
      {"axis errors, noise x0.2", 30, 5, 70, {{IE, 0.05}, {CA, 0.03}, {NPAE, 0.02}}, 0.2},
      {"axis errors, noise x5", 30, 5, 70, {{IE, 0.05}, {CA, 0.03}, {NPAE, 0.02}}, 5.0},
      {"IE .03 CA .02 TF .02, noise x0.2", 30, 2, 60, {{IE, 0.03}, {CA, 0.02}, {TF, 0.02}}, 0.2},
      {"IE .03 CA .02 TF .02, noise x5", 30, 2, 60, {{IE, 0.03}, {CA, 0.02}, {TF, 0.02}}, 5.0},
  };
  fmt::print("{} campaigns a scenario; the fit is told the default noise profile\n", campaigns);
  fmt::print("{:<46} {:>11} {:>11} {:>11} {:>8} {:>8}  {}\n", "scenario", "truth RMS°", "default°",
             "true terms°", "dflt/tr", "terms/tr", "default's choices (campaigns)");
  for (const auto& sc : scenarios) {
    std::mt19937_64 rng(24);
    double t2 = 0, d2 = 0, k2 = 0;
    int used = 0;
    std::map<std::string, int> choices;
    const NoiseModel sim_noise = NoiseModel{}.scaled(sc.noise_factor, sc.noise_factor);
    for (int c = 0; c < campaigns; ++c) {
      std::uniform_real_distribution<double> u(-1, 1);
      Calibration truth;
      truth.T_i_t = euler_to_matrix({deg_to_rad(2 * u(rng)), deg_to_rad(0.5 * u(rng)),
                                     deg_to_rad(0.5 * u(rng))});
      for (const auto& [t, v] : sc.truth_deg) truth.mount[t] = deg_to_rad(v);
      const auto ps = poses(rng, sc.sightings, sc.el_lo_deg, sc.el_hi_deg);
      const auto vs = poses(rng, 40, sc.el_lo_deg, sc.el_hi_deg);
      std::vector<Sighting> s, v;
      for (const auto& p : ps) s.push_back(simulate_sighting(truth, p, sim_noise, rng, "s"));
      for (const auto& p : vs) v.push_back(simulate_sighting(truth, p, sim_noise, rng, "v"));
      FineOptions dflt;
      dflt.terms = TermSelection::automatic;
      FineOptions told = dflt;
      told.terms = sc.truth_deg.empty() ? TermSelection::none : TermSelection::list;
      for (const auto& [t, v_] : sc.truth_deg) told.term_list[static_cast<int>(t)] = true;
      try {
        const FineResult rd = fine_calibrate(s, dflt);
        const FineResult rk = fine_calibrate(s, told);
        t2 += std::pow(rms_error(truth, v, vs), 2);
        d2 += std::pow(rms_error(rd.calibration, v, vs), 2);
        k2 += std::pow(rms_error(rk.calibration, v, vs), 2);
        ++choices[chosen(rd)];
        if (c == 0 && std::getenv("TCAL_BENCH_LOG"))
          for (const auto& l : rd.term_selection_log) fmt::print(stderr, "  {}\n", l);
        ++used;
      } catch (const std::exception& e) {
        fmt::print(stderr, "campaign {}: {}\n", c, e.what());
      }
    }
    const double t = std::sqrt(t2 / used), d = std::sqrt(d2 / used), k = std::sqrt(k2 / used);
    std::string ch;
    for (const auto& [name, n] : choices) ch += fmt::format("{}{} ({})", ch.empty() ? "" : "; ", name, n);
    fmt::print("{:<46} {:>11.5f} {:>11.5f} {:>11.5f} {:>8.3f} {:>8.3f}  {}\n", sc.name, t, d, k,
               d / t, k / t, ch);
  }
  return 0;
}
