// bench_check: `tcal check`'s false-alarm rate on null campaigns and its
// detection rate for steps in rot_x, rot_z and IE (issue 29, bench/README.md).
//
// Usage: bench_check [CAMPAIGNS=500] [CHECK_SIGHTINGS=6] [CAL_SIGHTINGS=12] [SEED=1]
//
// Each campaign: the default simulated campaign (docs/simulate.md: one
// target near the horizon, the vehicle turning through headings) calibrated
// by `tcal fine`'s defaults (ml, robust, no terms, noise estimated) from
// CAL_SIGHTINGS sightings; then CHECK_SIGHTINGS fresh sightings of the same
// truth (the null) or of the truth moved by a step, tested by check.
//
// Conventions: degrees at the interface; a rotation step δ about t's axis
// a is T_now = exp([δ e_a]×) T_i_t (parameter_block.hpp); an IE step adds to
// the mount's elevation index. The expectation beside each detection rate
// is the power of the test at the noncentrality the step gives under
// the stored covariance and noise (the Cramér–Rao information of the check
// sightings, the stored calibration's error a nuisance): λ = (JΔ)ᵀ(Σ + J C
// Jᵀ)⁻¹(JΔ), obtained as check's χ² of noiseless moved sightings against
// the unmoved truth with the stored uncertainty, and P(χ′²(dof, λ)/dof / (χ²_ν/ν) > the
// test's threshold), averaged over the campaigns: the noncentral F when the
// calibration estimated its noise scale (CheckResult::noise_dof).
#include <fmt/format.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "tcal/angle.hpp"
#include "tcal/calibration_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/campaign.hpp"
#include "tcal/check.hpp"
#include "tcal/fine.hpp"

using namespace tcal;

namespace {

/// P(F′ > f) for the noncentral F: (χ′²(d1, λ)/d1) / (χ²_d2/d2), d2 may be
/// +inf (the noncentral χ² test at d1 f). The Poisson mixture of central F
/// tails, summed around its mode in log space.
double noncentral_f_upper_tail(double f, int d1, double d2, double lambda) {
  if (lambda <= 0) return f_upper_tail(f, d1, d2);
  if (lambda > 1000.0 * d1 * f + 1e4) return 1.0;  // the mixture's mass is far above f
  const double h = lambda / 2;
  const int mode = static_cast<int>(h);
  const int width = static_cast<int>(10 * std::sqrt(h + 1)) + 20;
  double sum = 0;
  for (int j = std::max(0, mode - width); j <= mode + width; ++j) {
    const double w = std::exp(-h + j * std::log(h) - std::lgamma(j + 1.0));
    sum += w * f_upper_tail(f * d1 / (d1 + 2.0 * j), d1 + 2.0 * j, d2);
  }
  return std::min(1.0, sum);
}

struct Stored {
  Calibration cal;
  StoredUncertainty u;
};

Stored calibrate(const std::vector<Sighting>& s, const CampaignConfig& cfg) {
  FineOptions fo;
  fo.noise = cfg.noise;
  fo.estimate_noise = std::getenv("TCAL_BENCH_GIVEN_NOISE") == nullptr;
  fo.robust = std::getenv("TCAL_BENCH_NOT_ROBUST") == nullptr;
  const FineResult r = fine_calibrate(s, fo);
  const std::string text = calibration_to_json(fine_calibration_file(
      r, fo, s.size(), Provenance{"fine", "bench", "", "2026-12-22T00:00:00Z"}));
  Stored out{parse_calibration(text, "bench.json"), {}};
  out.u = stored_uncertainty(out.cal, "bench.json", text);
  return out;
}

enum class Kind { rot_x, rot_z, IE };
const char* name_of(Kind k) {
  return k == Kind::rot_x ? "rot_x" : k == Kind::rot_z ? "rot_z" : "IE";
}

CampaignConfig moved(const CampaignConfig& c, Kind k, double step_deg) {
  CampaignConfig m = c;
  if (k == Kind::IE) {
    m.truth.mount[MountTerm::IE] += deg_to_rad(step_deg);
  } else {
    const Eigen::Vector3d axis =
        k == Kind::rot_x ? Eigen::Vector3d::UnitX() : Eigen::Vector3d::UnitZ();
    m.truth.T_i_t =
        Eigen::AngleAxisd(deg_to_rad(step_deg), axis).toRotationMatrix() * c.truth.T_i_t;
  }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  const int campaigns = argc > 1 ? std::atoi(argv[1]) : 500;
  const int n_check = argc > 2 ? std::atoi(argv[2]) : 6;
  const int n_cal = argc > 3 ? std::atoi(argv[3]) : 12;
  const unsigned seed = argc > 4 ? static_cast<unsigned>(std::atoi(argv[4])) : 1u;
  CampaignConfig cfg = read_campaign_config(std::nullopt);
  cfg.sightings = n_cal;
  cfg.verification = n_check;

  std::vector<Stored> stored;
  stored.reserve(static_cast<std::size_t>(campaigns));
  int alarms = 0, f_tests = 0, with_excluded = 0, alarms_excluded = 0, naive = 0;
  for (int k = 0; k < campaigns; ++k) {
    const unsigned s = seed + static_cast<unsigned>(k);
    stored.push_back(calibrate(simulate_campaign(cfg, s).calibration.sightings, cfg));
    const auto ver = simulate_campaign(cfg, s + 1000000u).verification.sightings;
    const CheckResult r = check_calibration(stored.back().cal, stored.back().u, ver);
    alarms += !r.holds;
    f_tests += r.statistic == "F";
    naive += r.chi2 > chi2_quantile_upper(0.05, r.dof);
    const auto& fit = stored.back().cal.extra["fit"];
    if (fit.value("excluded_count", 0) > 0) {
      ++with_excluded;
      alarms_excluded += !r.holds;
    }
  }
  const double rate = static_cast<double>(alarms) / campaigns;
  fmt::print("bench_check: {} campaigns, calibration from {} sightings, check on {}, level 5 %\n",
             campaigns, n_cal, n_check);
  fmt::print(
      "null: false-alarm rate {:.2f} % ({} of {}; binomial σ {:.2f} %); F test in {} of {}\n",
      100 * rate, alarms, campaigns, 100 * std::sqrt(0.05 * 0.95 / campaigns), f_tests, campaigns);
  fmt::print(
      "      calibrations that excluded a sighting: {} of {}, false alarms among them {:.1f} %; "
      "among the others {:.2f} %\n"
      "      with the χ²({}) quantile instead of F (the noise scale taken as known): {:.2f} %\n\n",
      with_excluded, campaigns, with_excluded ? 100.0 * alarms_excluded / with_excluded : 0.0,
      campaigns > with_excluded ? 100.0 * (alarms - alarms_excluded) / (campaigns - with_excluded)
                                : 0.0,
      2 * n_check, 100.0 * naive / campaigns);

  // compare: two independent calibrations of one truth (the stored one of
  // campaign k and one from campaign k's twin seed), χ² under C_A + C_B.
  {
    int rejected = 0, dof = 0;
    double sum = 0, sum2 = 0;
    for (int k = 0; k < campaigns; ++k) {
      const unsigned s = seed + static_cast<unsigned>(k) + 2000000u;
      const Stored b = calibrate(simulate_campaign(cfg, s).calibration.sightings, cfg);
      const Stored& a = stored[static_cast<std::size_t>(k)];
      const CompareResult r = compare_calibrations(a.cal, a.u, b.cal, b.u);
      rejected += !r.consistent;
      sum += r.chi2;
      sum2 += r.chi2 * r.chi2;
      dof = r.dof;
    }
    const double mean = sum / campaigns, var = sum2 / campaigns - mean * mean;
    fmt::print(
        "compare, {} pairs of independent calibrations: χ² mean {:.3f}, variance {:.3f} (χ²({}): "
        "{}, {}); rejected at 5 %: {:.2f} %\n\n",
        campaigns, mean, var, dof, dof, 2 * dof, 100.0 * rejected / campaigns);
  }

  CampaignConfig quiet = cfg;
  quiet.noise = NoiseModel{0, 0, 0, 0, 0, 0, 0};
  fmt::print(
      "| step | parameter | detected | expected (CR) | named correctly (detected, step ≥ 3σ) |\n");
  fmt::print("|---|---|---|---|---|\n");
  for (Kind kind : {Kind::rot_x, Kind::rot_z, Kind::IE}) {
    for (double step : {0.01, 0.02, 0.05, 0.1, 0.2}) {
      int detected = 0, big = 0, named = 0;
      double expected = 0;
      const CampaignConfig m = moved(cfg, kind, step);
      const CampaignConfig mq = moved(quiet, kind, step);
      for (int k = 0; k < campaigns; ++k) {
        const unsigned s = seed + static_cast<unsigned>(k);
        const Stored& st = stored[static_cast<std::size_t>(k)];
        const auto ver = simulate_campaign(m, s + 1000000u).verification.sightings;
        const CheckResult r = check_calibration(st.cal, st.u, ver);
        // The noncentrality: noiseless moved sightings against the unmoved
        // truth, with the stored uncertainty.
        Calibration truth = cfg.truth;
        const auto clean = simulate_campaign(mq, s + 1000000u).verification.sightings;
        const CheckResult nc = check_calibration(truth, st.u, clean);
        expected += noncentral_f_upper_tail(r.threshold_chi2 / r.dof, r.dof, r.noise_dof, nc.chi2);
        if (r.holds) continue;
        ++detected;
        const CheckParameter* p = nullptr;
        for (const auto& c : r.correction)
          if (c.name == name_of(kind)) p = &c;
        if (p && p->step_sigma && step >= 3 * *p->step_sigma) {
          ++big;
          named += r.moved_most && r.correction[*r.moved_most].name == name_of(kind);
        }
      }
      fmt::print("| {:.2f}° | {} | {:.1f} % | {:.1f} % | {} |\n", step, name_of(kind),
                 100.0 * detected / campaigns, 100.0 * expected / campaigns,
                 big ? fmt::format("{:.1f} % of {}", 100.0 * named / big, big) : "—");
    }
  }
  return 0;
}
