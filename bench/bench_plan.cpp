// Validation of `tcal plan` (issue 15; not a timing): the predicted
// calibration error (SPEC 5.4, plan.hpp) against Monte Carlo fits of the
// same plan, and a chosen plan against random plans of the same size.
//
// Monte Carlo: the plan's stops (the campaign's calibration drive at its
// seed) are measured again and again with fresh noise (simulate_stops(),
// the measurement of `tcal simulate`), each campaign is calibrated by
// fine_calibrate() with the plan's terms, and the calibration's own error is
// measured on the noise-free verification directions: display() of the
// fitted calibration at the true encoders against the true target. The MC
// figure is √(mean over campaigns and rows of the squared error), the
// quantity whose prediction is predicted_pointing_sigma_deg.
//
// Usage: bench_plan [seeds=200] [random_plans=40] [CONFIG.json ...]
// (without configs: the bundled campaign, read from
// examples/campaign/config.json: run from the source tree, and three
// built-in variants).
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "tcal/angle.hpp"
#include "tcal/campaign.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/plan.hpp"
#include "tcal/pointing.hpp"
#include "tcal/rotation.hpp"
#include "tcal/simulate.hpp"

using namespace tcal;
using json = nlohmann::json;

namespace {

CampaignConfig quiet(CampaignConfig c) {
  c.noise = NoiseModel{0, 0, 0, 0, 0, 0, 0};
  return c;
}

/// Per-campaign RMS calibration error (deg) of fits of `stops`; refused
/// fits give +inf.
std::vector<double> monte_carlo(const CampaignConfig& cfg, const std::vector<CampaignStop>& stops,
                                const SimulatedDrive& ver, const PlanOptions& po, int seeds,
                                unsigned seed0, bool defaults) {
  std::vector<double> out;
  for (int k = 0; k < seeds; ++k) {
    const SimulatedDrive d = simulate_stops(cfg, stops, seed0 + static_cast<unsigned>(k));
    FineOptions fo;
    fo.noise = cfg.noise;
    fo.lever_arm_i_m = cfg.truth.lever_arm_i_m;
    const bool any = std::any_of(po.terms.begin(), po.terms.end(), [](bool b) { return b; });
    fo.terms = any ? TermSelection::list : TermSelection::none;
    fo.term_list = po.terms;
    if (!defaults) fo.robust = false, fo.estimate_noise = false;
    try {
      const FineResult r = fine_calibrate(d.sightings, fo);
      double s2 = 0;
      for (std::size_t v = 0; v < ver.sightings.size(); ++v) {
        const Sighting& s = ver.sightings[v];
        const double e =
            pointing_error(display(r.calibration, s.attitude, *s.encoder), ver.true_targets[v])
                .total_deg;
        s2 += e * e;
      }
      out.push_back(std::sqrt(s2 / static_cast<double>(ver.sightings.size())));
    } catch (const Error&) {
      out.push_back(INFINITY);
    }
  }
  return out;
}

double rms(const std::vector<double>& v) {
  double s = 0;
  std::size_t n = 0;
  for (double x : v)
    if (std::isfinite(x)) s += x * x, ++n;
  return n ? std::sqrt(s / static_cast<double>(n)) : NAN;
}
double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

PlanOptions options_for(const CampaignConfig& cfg) {
  PlanOptions po;
  for (int t = 0; t < kMountTermCount; ++t)
    po.terms[static_cast<std::size_t>(t)] =
        cfg.truth.mount.term_rad[static_cast<std::size_t>(t)] != 0;
  po.lever_arm_i_m = cfg.truth.lever_arm_i_m;
  return po;
}

struct Case {
  std::string name;
  CampaignConfig cfg;
};

std::vector<Case> builtin_cases() {
  std::vector<Case> c;
  c.push_back({"bundled (examples/campaign, IE)",
               read_campaign_config(std::string("examples/campaign/config.json"))});
  // Axis errors with targets spread in elevation (IE, CA, NPAE separable).
  c.push_back(
      {"axis terms IE CA NPAE, targets to 30 deg", campaign_config_from_json(json::parse(R"({
    "seed": 7, "truth": {"mount": {"IE_deg": 0.02, "CA_deg": -0.015, "NPAE_deg": 0.01}},
    "targets": [{"az_deg": 30, "range_m": 8000, "dh_m": 0}, {"az_deg": 150, "range_m": 3000, "dh_m": 1700},
                {"az_deg": 260, "range_m": 5000, "dh_m": 900}],
    "sightings": 24, "tilt_deg": 4})"),
                                                                             "axis")});
  // Near targets with a known lever arm, larger INS noise.
  c.push_back(
      {"near targets 400-900 m, lever arm, INS 0.05 deg", campaign_config_from_json(json::parse(R"({
    "seed": 11, "truth": {"alpha_deg": 3.0, "beta_deg": -0.4, "gamma_deg": 0.7, "lever_arm_i_m": [0.3, -0.5, 1.2]},
    "noise": {"heading_deg": 0.05, "pitch_deg": 0.01, "roll_deg": 0.01, "position_m": 0.5},
    "targets": [{"az_deg": 10, "range_m": 400, "dh_m": 30}, {"az_deg": 200, "range_m": 900, "dh_m": 5}],
    "sightings": 16, "vehicle_move_m": 50})"),
                                                                                    "near")});
  // A night on stars, elevation index and collimation.
  c.push_back({"stars, IE CA", campaign_config_from_json(json::parse(R"({
    "seed": 5, "truth": {"mount": {"IE_deg": -0.01, "CA_deg": 0.02}},
    "noise": {"target_angle_deg": 0.0},
    "stars": [{"ra_deg": 101.287, "dec_deg": -16.716}, {"ra_deg": 279.235, "dec_deg": 38.784},
              {"ra_deg": 213.915, "dec_deg": 19.182}, {"ra_deg": 37.955, "dec_deg": 89.264},
              {"ra_deg": 88.793, "dec_deg": 7.407}, {"ra_deg": 310.358, "dec_deg": 45.280}],
    "sightings": 18, "tilt_deg": 1})"),
                                                         "stars")});
  return c;
}

}  // namespace

int main(int argc, char** argv) {
  const int seeds = argc > 1 ? std::atoi(argv[1]) : 200;
  const int random_plans = argc > 2 ? std::atoi(argv[2]) : 40;
  std::vector<Case> cases;
  for (int a = 3; a < argc; ++a)
    cases.push_back({argv[a], read_campaign_config(std::string(argv[a]))});
  if (cases.empty()) cases = builtin_cases();

  fmt::print("Predicted vs Monte Carlo calibration error ({} noisy campaigns of each plan)\n",
             seeds);
  fmt::print("{:<48} {:>12} {:>12} {:>7} {:>12} {:>7}\n", "plan", "predicted°", "MC given°",
             "ratio", "MC default°", "ratio");
  for (const Case& c : cases) {
    const Campaign q = simulate_campaign(quiet(c.cfg), c.cfg.seed);
    const PlanOptions po = options_for(c.cfg);
    const PlanPrediction p = predict_calibration(q.calibration.sightings, q.verification.sightings,
                                                 c.cfg.truth, c.cfg.noise, po);
    const double given =
        rms(monte_carlo(c.cfg, q.calibration.stops, q.verification, po, seeds, 1000, false));
    const double dflt =
        rms(monte_carlo(c.cfg, q.calibration.stops, q.verification, po, seeds, 1000, true));
    fmt::print("{:<48} {:>12.6f} {:>12.6f} {:>7.3f} {:>12.6f} {:>7.3f}\n", c.name,
               p.predicted_pointing_sigma_deg, given, given / p.predicted_pointing_sigma_deg, dflt,
               dflt / p.predicted_pointing_sigma_deg);
    for (const auto& w : p.warnings) fmt::print("    warning: {}\n", w);
  }

  {
    // A track with INS rates (SPEC 5.1): the latency is fitted. White
    // errors and no rate noise, so that the fit's model holds.
    Calibration truth;
    truth.T_i_t = euler_to_matrix({deg_to_rad(2.0), deg_to_rad(-0.3), deg_to_rad(0.4)});
    TrackConfig tc;
    tc.rate_hz = 4.0;
    tc.correlation_time_s = 0.0;
    tc.rate_noise_deg_s = 0.0;
    truth.latency_s = tc.latency_s;
    TrackConfig still = tc;
    still.noise = NoiseModel{0, 0, 0, 0, 0, 0, 0};
    std::mt19937_64 rng0(1);
    std::vector<TruePose> poses;
    const std::vector<Sighting> plan = simulate_track(truth, still, rng0, &poses);
    const PlanPrediction p = predict_calibration(plan, plan, truth, tc.noise, PlanOptions{});
    double mc[2], ml[2];
    for (int variant = 0; variant < 2; ++variant) {
      double s2 = 0, l2 = 0;
      std::size_t n = 0;
      for (int k = 0; k < seeds; ++k) {
        std::mt19937_64 rng(100 + static_cast<unsigned>(k));
        FineOptions fo;
        fo.noise = tc.noise;
        if (variant == 0) fo.robust = false, fo.estimate_noise = false;
        const FineResult r = fine_calibrate(simulate_track(truth, tc, rng), fo);
        l2 += std::pow(r.calibration.latency_s - tc.latency_s, 2);
        for (std::size_t v = 0; v < plan.size(); ++v) {
          const double e =
              pointing_error(display(r.calibration, attitude_at(plan[v], r.calibration.latency_s),
                                     *plan[v].encoder),
                             poses[v].target_n)
                  .total_deg;
          s2 += e * e, ++n;
        }
      }
      mc[variant] = std::sqrt(s2 / static_cast<double>(n)), ml[variant] = std::sqrt(l2 / seeds);
    }
    // The first-order latency model's own error (½ × attitude acceleration
    // × latency²): a bias of every fit, which no covariance includes.
    double b2 = 0;
    for (std::size_t v = 0; v < plan.size(); ++v)
      b2 += std::pow(
          pointing_error(display(truth, attitude_at(plan[v], truth.latency_s), *plan[v].encoder),
                         poses[v].target_n)
              .total_deg,
          2);
    const double bias = std::sqrt(b2 / static_cast<double>(plan.size()));
    const double pp = p.predicted_pointing_sigma_deg;
    const double pl = p.parameters.find("latency_s")->sigma;
    fmt::print("{:<48} {:>12.6f} {:>12.6f} {:>7.3f} {:>12.6f} {:>7.3f}\n",
               "track 120 s at 4 Hz, latency fitted", pp, mc[0], mc[0] / pp, mc[1], mc[1] / pp);
    fmt::print(
        "    latency sigma: predicted {:.6f} s, Monte Carlo given {:.6f} s ({:.3f}), "
        "default {:.6f} s ({:.3f})\n",
        pl, ml[0], ml[0] / pl, ml[1], ml[1] / pl);
    fmt::print(
        "    the truth's own error (latency model, second order): {:.6f} deg; "
        "sqrt(predicted^2 + that^2) = {:.6f} deg, ratio to MC default {:.3f}\n",
        bias, std::hypot(pp, bias), mc[1] / std::hypot(pp, bias));
  }

  // Chosen against random 6-stop plans from the same 72 candidates: those
  // of the bundled campaign's ranges (every heading, tilts to 2.5°), and the
  // stops a road allows (road_site_stops()).
  const CampaignConfig& cfg = cases.front().cfg;
  CampaignConfig wide = quiet(cfg);
  wide.sightings = 72;
  const Campaign q = simulate_campaign(quiet(cfg), cfg.seed);
  const PlanOptions po = options_for(cfg);
  const SimulatedDrive ranges = simulate_campaign(wide, cfg.seed).calibration;
  const SimulatedDrive road = simulate_stops(quiet(cfg), road_site_stops(cfg, 4), 1, "c");
  for (const auto& [what, cand] :
       {std::pair<const char*, const SimulatedDrive*>{"the config's ranges", &ranges},
        {"a road (60 stops heading 20-50 deg, 12 turnouts)", &road}}) {
    const PlanChoice ch =
        choose_stops(cand->sightings, q.verification.sightings, cfg.truth, cfg.noise, po, 6);
    std::vector<CampaignStop> chosen;
    for (std::size_t k : ch.order) chosen.push_back(cand->stops[k]);
    const std::vector<double> mc_chosen =
        monte_carlo(cfg, chosen, q.verification, po, seeds, 5000, true);
    std::mt19937_64 rng(99);
    std::vector<double> mc_random;
    std::size_t refused = 0;
    const int per_plan = std::max(1, seeds / 10);
    for (int r = 0; r < random_plans; ++r) {
      std::vector<std::size_t> idx(cand->stops.size());
      std::iota(idx.begin(), idx.end(), 0);
      std::shuffle(idx.begin(), idx.end(), rng);
      std::vector<CampaignStop> pick;
      for (int k = 0; k < 6; ++k) pick.push_back(cand->stops[idx[static_cast<std::size_t>(k)]]);
      for (double e : monte_carlo(cfg, pick, q.verification, po, per_plan,
                                  9000 + 100 * static_cast<unsigned>(r), true)) {
        mc_random.push_back(e);
        refused += !std::isfinite(e);
      }
    }
    fmt::print("\n6 stops from 72 candidates, {} ({}): chosen", what, cases.front().name);
    for (std::size_t k : ch.order) fmt::print(" {}", cand->sightings[k].id);
    fmt::print("\npredicted after each stop (deg):");
    for (double v : ch.predicted_after_each_stop_deg) fmt::print(" {:.5f}", v);
    const double mc = median(mc_chosen), mr = median(mc_random);
    fmt::print(
        "\nmedian calibration error: chosen {:.6f} deg ({} campaigns), random {:.6f} deg "
        "({} plans x {} campaigns, {} refused); random / chosen = {:.2f}\n",
        mc, mc_chosen.size(), mr, random_plans, per_plan, refused, mr / mc);
  }
  return 0;
}
