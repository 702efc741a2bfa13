// Speed of guidance, display and the fine calibration (Google Benchmark).
#include <benchmark/benchmark.h>

#include <random>

#include "tcal/angle.hpp"
#include "tcal/fine.hpp"
#include "tcal/pointing.hpp"
#include "tcal/simulate.hpp"

using namespace tcal;

namespace {
Calibration calibration(bool terms) {
  Calibration c;
  c.T_i_t = euler_to_matrix({0.02, -0.003, 0.001});
  if (terms)
    for (auto& t : c.mount.term_rad) t = deg_to_rad(0.03);
  return c;
}

/// One pointing call per iteration, sweeping the azimuth; `op` is guide or display.
template <typename Op>
void BM_Pointing(benchmark::State& st, Op op) {
  const Calibration c = calibration(st.range(0) != 0);
  const Attitude att{123.4, 1.2, -0.7};
  double az = 0;
  for (auto _ : st) {
    az += 0.001;
    benchmark::DoNotOptimize(op(c, att, AzElDeg{az, 1.5}));
  }
}
const auto kGuide = [](const Calibration& c, const Attitude& a, const AzElDeg& x) {
  return guide(c, a, x);
};
const auto kDisplay = [](const Calibration& c, const Attitude& a, const AzElDeg& x) {
  return display(c, a, x);
};
BENCHMARK_CAPTURE(BM_Pointing, guide, kGuide)->Arg(0)->Arg(1)->ArgName("terms");
BENCHMARK_CAPTURE(BM_Pointing, display, kDisplay)->Arg(0)->Arg(1)->ArgName("terms");

void BM_Fine(benchmark::State& st) {
  std::mt19937_64 rng(7);
  const Calibration truth = calibration(false);
  std::vector<Sighting> s;
  for (const auto& p : field_poses(rng, static_cast<int>(st.range(0)), 40.0, 2.5, 3, 20.0))
    s.push_back(simulate_sighting(truth, p, NoiseModel{}, rng, "s"));
  FineOptions o;
  o.terms = TermSelection::none;
  for (auto _ : st) benchmark::DoNotOptimize(fine_calibrate(s, o));
  st.SetComplexityN(st.range(0));
}
BENCHMARK(BM_Fine)->RangeMultiplier(10)->Range(10, 1000000)->Unit(benchmark::kMillisecond)->Complexity();
}  // namespace

BENCHMARK_MAIN();
