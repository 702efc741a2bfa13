// Accuracy of the fine calibration (issue 13's benchmark; not a timing) on
// simulated campaigns of the two kinds the paper cannot do:
//  * a night on stars alone (SPEC 5.3), verified on other stars;
//  * near targets at 300 m – 2 km with a 2 m lever arm (SPEC 5.2), the arm
//    known (surveyed), estimated (--estimate-lever-arm, the sightings read
//    without it; the error |L̂ − L| is reported) and, to show what it is
//    worth, ignored.
// For each campaign: `fine_calibrate` with tcal fine's defaults (maximum
// likelihood, robust, mount terms automatic), the RMS pointing error on the
// campaign's verification drive against the true target angles, and its
// ratio to the RMS error of the true calibration on the same drive. The
// issue asks for ≤ 1.10.
//
// Usage: bench_sky_and_lever [campaigns=100] [sightings=30]
#include <fmt/format.h>

#include <cmath>
#include <cstdlib>
#include <vector>

#include "tcal/campaign.hpp"
#include "tcal/fine.hpp"
#include "tcal/lever_arm.hpp"
#include "tcal/pointing.hpp"

using namespace tcal;

namespace {
double rms_error(const Calibration& cal, const SimulatedDrive& d) {
  double s = 0;
  for (std::size_t k = 0; k < d.sightings.size(); ++k) {
    const Sighting& x = d.sightings[k];
    const PointingError e = pointing_error(display(cal, x.attitude, *x.encoder), d.true_targets[k]);
    s += e.total_deg * e.total_deg;
  }
  return std::sqrt(s / d.sightings.size());
}

// Bright stars (J2000 ICRS, Hipparcos; proper motions left out: truth and
// measurement use the same catalogue).
const Star kStars[] = {
    {101.2872, -16.7161}, {213.9153, 19.1824},  {279.2347, 38.7837},  {79.1723, 45.9980},
    {78.6345, -8.2016},   {114.8255, 5.2250},   {88.7929, 7.4071},    {297.6958, 8.8683},
    {68.9802, 16.5093},   {247.3519, -26.4320}, {201.2983, -11.1613}, {116.3290, 28.0262},
    {310.3580, 45.2803},  {152.0930, 11.9672},  {37.9546, 89.2641},   {165.9320, 61.7510},
    {206.8852, 49.3133},  {344.4127, -29.6222}, {113.6494, 31.8883},  {51.0807, 49.8612}};

struct Row {
  std::string name;
  CampaignConfig cfg;  // the defaults of tcal simulate: paper-like truth
  bool ignore_lever = false;
  bool estimate_lever = false;
  bool told_default_noise = false;  // the fit told NoiseModel{}, not the simulation's noise
};
Row make_row(const std::string& name) {
  Row r;
  r.name = name;
  r.cfg = read_campaign_config(std::nullopt);
  return r;
}
}  // namespace

int main(int argc, char** argv) {
  const int campaigns = argc > 1 ? std::atoi(argv[1]) : 100;
  const int n = argc > 2 ? std::atoi(argv[2]) : 30;
  std::vector<Row> rows;
  {
    Row r = make_row("night, 20 stars, 8 h");
    r.cfg.stars.assign(std::begin(kStars), std::end(kStars));
    r.cfg.night_start_utc = "2026-04-12T12:00:00Z";
    r.cfg.night_duration_s = 8 * 3600;
    r.cfg.vehicle_move_m = 300;
    rows.push_back(r);
  }
  {
    Row r = make_row("near targets 300 m-2 km, 2 m arm known");
    r.cfg.targets = {{20, 300, 5}, {110, 700, -8}, {200, 1200, 15}, {290, 2000, -20}};
    r.cfg.vehicle_move_m = 30;
    r.cfg.truth.lever_arm_i_m = {0.3, 2.0, 0.5};  // |arm| = 2.1 m
    // Near targets need surveyed (RTK GNSS) positions: 1 m would be 0.27° at
    // 300 m, drowning the arm and everything else.
    r.cfg.noise.position_m = 0.02;
    rows.push_back(r);
    Row m = r;
    m.name = "near targets, 2 m arm known, positions 1 m";
    m.cfg.noise.position_m = 1.0;
    rows.push_back(m);
    Row est = r;
    est.name = "near targets, the same arm estimated";
    est.ignore_lever = est.estimate_lever = true;
    rows.push_back(est);
    // Issue 24: the user does not say the positions are RTK; the fit is told
    // the default profile (positions 1 m), 50× worse than the truth.
    Row told = est;
    told.name = "near targets, arm estimated, told 1 m positions";
    told.told_default_noise = true;
    rows.push_back(told);
    Row ig = r;
    ig.name = "near targets, the same arm ignored";
    ig.ignore_lever = true;
    rows.push_back(ig);
  }
  fmt::print("{} campaigns x {} sightings (+{} verification sightings each), default noise model\n",
             campaigns, n, rows.front().cfg.verification);
  fmt::print("{:<46} {:>12} {:>12} {:>10} {:>10}\n", "scenario", "truth RMS°", "fine RMS°",
             "fine/true", "worst");
  for (auto& row : rows) {
    row.cfg.sightings = n;
    double t2 = 0, f2 = 0, worst = 0, arm_worst = 0, arm2 = 0;
    int used = 0;
    for (int c = 0; c < campaigns; ++c) {
      Campaign camp = simulate_campaign(row.cfg, 1000 + c);
      if (row.ignore_lever)
        for (Sighting& s : camp.calibration.sightings)
          s.target_n = target_angles(*s.vehicle_position, *s.target_position).azel();
      FineOptions opt;
      opt.terms = TermSelection::automatic;
      opt.noise = row.told_default_noise ? NoiseModel{} : row.cfg.noise;
      opt.estimate_lever_arm = row.estimate_lever;
      try {
        const FineResult r = fine_calibrate(camp.calibration.sightings, opt);
        const double et = rms_error(row.cfg.truth, camp.verification);
        const double ef = rms_error(r.calibration, camp.verification);
        t2 += et * et;
        f2 += ef * ef;
        worst = std::max(worst, ef / et);
        const double arm = (r.calibration.lever_arm_i_m - row.cfg.truth.lever_arm_i_m).norm();
        arm_worst = std::max(arm_worst, arm);
        arm2 += arm * arm;
        ++used;
      } catch (const std::exception& e) {
        fmt::print("  campaign {}: {}\n", c, e.what());
      }
    }
    const double t = std::sqrt(t2 / used), f = std::sqrt(f2 / used);
    fmt::print("{:<46} {:>12.5f} {:>12.5f} {:>10.3f} {:>10.3f}   ({} campaigns)\n", row.name, t, f,
               f / t, worst, used);
    if (row.estimate_lever)
      fmt::print("{:<46} lever arm error: RMS {:.3f} m, worst {:.3f} m\n", "", std::sqrt(arm2 / used),
                 arm_worst);
  }
  return 0;
}
