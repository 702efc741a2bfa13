// Coverage of the reported σ (issue 31): over many simulated campaigns, the
// fraction of truths within 1σ, 2σ and 3σ of every reported parameter, and
// the largest |error|/σ, on designs whose sightings separate the parameters
// and on designs that do not:
//  * elevations 5–70°, IE, CA, NPAE and TF each drawn N(0, tol²)
//    (tol = kTermToleranceDeg, the tolerance the fit assumes of a term it
//    cannot see): the terms separate;
//  * elevations −2–5°, IE and CA drawn N(0, tol²): CA is absorbed by the
//    rotation (a turn about the vertical), TF by IE;
//  * the bundled campaign (targets 10–12 km away, true lever arm 0, IE
//    0.02°) with the lever arm estimated: IE and TF are absorbed by lever_z.
// For a Gaussian error the rates are 68.3 %, 95.4 % and 99.7 %. The last
// column is the calibration's own pointing error on noise-free
// verification sightings of the same design (RMS over them) divided by the
// predicted pointing σ of the file, as an RMS over the campaigns: 1 when
// the prediction is honest.
// Usage: bench_coverage [CAMPAIGNS=200] [SIGHTINGS=60]
#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <random>
#include <string>
#include <vector>

#include "../src/fine_fit.hpp"
#include "tcal/campaign.hpp"
#include "tcal/fine.hpp"
#include "tcal/pointing.hpp"
#include "tcal/rotation.hpp"
#include "tcal/simulate.hpp"

using namespace tcal;

namespace {

struct Tally {
  std::size_t n = 0, in1 = 0, in2 = 0, in3 = 0;
  double worst = 0;
  void add(double err, double sigma) {
    if (!(sigma > 0)) return;
    const double z = std::abs(err) / sigma;
    ++n;
    in1 += z <= 1;
    in2 += z <= 2;
    in3 += z <= 3;
    worst = std::max(worst, z);
  }
  std::string row() const {
    if (n == 0) return fmt::format("{:>8} {:>7} {:>7} {:>7} {:>8}", 0, "-", "-", "-", "-");
    const double d = static_cast<double>(n);
    return fmt::format("{:>8} {:>6.1f}% {:>6.1f}% {:>6.1f}% {:>8.2f}", n, 100 * in1 / d,
                       100 * in2 / d, 100 * in3 / d, worst);
  }
};

struct Result {
  Tally rotation, terms, lever;
  double pointing2 = 0;
  int campaigns = 0, refused = 0;
};

double uniform(std::mt19937_64& rng, double a, double b) {
  return std::uniform_real_distribution<double>(a, b)(rng);
}

/// The calibration's own pointing error on `poses` (sighted without noise
/// by `truth`), RMS, degrees.
double pointing_error_deg(const Calibration& cal, const Calibration& truth,
                          const std::vector<TruePose>& poses, std::mt19937_64& rng) {
  NoiseModel none;
  none.heading_deg = none.pitch_deg = none.roll_deg = none.tracking_deg = none.encoder_deg = 0;
  none.target_angle_deg = none.position_m = 0;
  double s2 = 0;
  for (const TruePose& p : poses) {
    const Sighting s = simulate_sighting(truth, p, none, rng, "v");
    const PointingError e = pointing_error(display(cal, s.attitude, *s.encoder), p.target_n);
    s2 += e.total_deg * e.total_deg;
  }
  return std::sqrt(s2 / static_cast<double>(poses.size()));
}

void tally(Result& out, const FineResult& r, const Calibration& truth) {
  const EulerRad e = matrix_to_euler(r.calibration.T_i_t), t = matrix_to_euler(truth.T_i_t);
  const double d[3] = {e.alpha_rad - t.alpha_rad, e.beta_rad - t.beta_rad,
                       e.gamma_rad - t.gamma_rad};
  for (int k = 0; k < 3; ++k) out.rotation.add(d[k], std::sqrt(r.angles_covariance(k, k)));
  for (int k = 0; k < kMountTermCount; ++k) {
    if (!r.terms_fitted[k]) continue;
    const MountTerm m = static_cast<MountTerm>(k);
    out.terms.add(r.calibration.mount[m] - truth.mount[m], r.term_sigma_rad(m));
  }
  for (const char* name : {"lever_x_m", "lever_y_m", "lever_z_m"}) {
    const Parameter* p = r.parameters.find(name);
    if (!p || !p->fitted) continue;
    const int c = name[6] - 'x';
    out.lever.add(p->value - truth.lever_arm_i_m[c], p->sigma);
  }
}

/// Campaigns of `n` sightings at elevations [lo, hi] from random vehicle
/// attitudes, the truth's terms `drawn` each N(0, tol²).
Result pose_design(int campaigns, int n, double lo, double hi, std::vector<MountTerm> drawn) {
  Result out;
  const double tol = deg_to_rad(fine_detail::kTermToleranceDeg);
  for (int c = 0; c < campaigns; ++c) {
    std::mt19937_64 rng(7000 + c);
    std::normal_distribution<double> N(0.0, 1.0);
    Calibration truth;
    truth.T_i_t = euler_to_matrix(EulerRad{deg_to_rad(uniform(rng, -2, 2)),
                                           deg_to_rad(uniform(rng, -2, 2)),
                                           deg_to_rad(uniform(rng, -2, 2))});
    for (MountTerm t : drawn) truth.mount[t] = tol * N(rng);
    const auto poses = [&](int count) {
      std::vector<TruePose> p;
      for (int k = 0; k < count; ++k)
        p.push_back({{uniform(rng, 0, 360), uniform(rng, -3, 3), uniform(rng, -3, 3)},
                     {uniform(rng, 0, 360), uniform(rng, lo, hi)}});
      return p;
    };
    std::vector<Sighting> s;
    for (const TruePose& p : poses(n))
      s.push_back(simulate_sighting(truth, p, NoiseModel{}, rng, std::to_string(s.size() + 1)));
    FineOptions opt;
    opt.terms = TermSelection::automatic;
    try {
      const FineResult r = fine_calibrate(s, opt);
      tally(out, r, truth);
      const double e = pointing_error_deg(r.calibration, truth, poses(20), rng);
      out.pointing2 += std::pow(e / r.predicted_pointing_sigma_deg, 2);
      ++out.campaigns;
    } catch (const std::exception&) {
      ++out.refused;
    }
  }
  return out;
}

/// The bundled campaign's design, the lever arm estimated.
Result far_lever(int campaigns, int n) {
  Result out;
  CampaignConfig cfg = read_campaign_config(std::string("examples/campaign/config.json"));
  cfg.sightings = n;
  for (int c = 0; c < campaigns; ++c) {
    const Campaign camp = simulate_campaign(cfg, 5000 + c);
    FineOptions opt;
    opt.terms = TermSelection::automatic;
    opt.estimate_lever_arm = true;
    try {
      const FineResult r = fine_calibrate(camp.calibration.sightings, opt);
      tally(out, r, cfg.truth);
      double s2 = 0;
      const SimulatedDrive& v = camp.verification;
      for (std::size_t k = 0; k < v.sightings.size(); ++k) {
        // The calibration's error alone: its display against the truth's,
        // from the same (noisy) readings.
        const Sighting& x = v.sightings[k];
        const PointingError e = pointing_error(display(r.calibration, x.attitude, *x.encoder),
                                               display(cfg.truth, x.attitude, *x.encoder));
        s2 += e.total_deg * e.total_deg;
      }
      const double e = std::sqrt(s2 / static_cast<double>(v.sightings.size()));
      out.pointing2 += std::pow(e / r.predicted_pointing_sigma_deg, 2);
      ++out.campaigns;
    } catch (const std::exception&) {
      ++out.refused;
    }
  }
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  const int campaigns = argc > 1 ? std::atoi(argv[1]) : 200;
  const int n = argc > 2 ? std::atoi(argv[2]) : 60;
  fmt::print("{} campaigns x {} sightings a design; terms auto, noise estimated; tol {}° 1σ\n",
             campaigns, n, fine_detail::kTermToleranceDeg);
  fmt::print("{:<44} {:<9} {:>8} {:>7} {:>7} {:>7} {:>8}\n", "design", "params", "count",
             "<=1σ", "<=2σ", "<=3σ", "max|z|");
  const auto print = [&](const std::string& name, const Result& r) {
    fmt::print("{:<44} {:<9} {}\n", name, "rotation", r.rotation.row());
    fmt::print("{:<44} {:<9} {}\n", "", "terms", r.terms.row());
    if (r.lever.n) fmt::print("{:<44} {:<9} {}\n", "", "lever arm", r.lever.row());
    fmt::print("{:<44} pointing error / predicted σ, RMS over {} campaigns: {:.2f} ({} refused)\n",
               "", r.campaigns, r.campaigns ? std::sqrt(r.pointing2 / r.campaigns) : 0.0,
               r.refused);
  };
  print("elevations 5-70°, IE CA NPAE TF ~ N(0, tol²)",
        pose_design(campaigns, n, 5, 70,
                    {MountTerm::IE, MountTerm::CA, MountTerm::NPAE, MountTerm::TF}));
  print("elevations -2-5°, IE CA ~ N(0, tol²)",
        pose_design(campaigns, n, -2, 5, {MountTerm::IE, MountTerm::CA}));
  print("bundled campaign (10 km), lever arm estimated", far_lever(campaigns, n));
  return 0;
}
