// Model choice by prediction (issue 24): the leave-one-out prediction error
// against refits without each sighting, term priors against the Gaussian
// posterior's closed form, and the physical terms fitted together where
// one at a time each stands too weakly.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "../src/fine_fit.hpp"
#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/pointing.hpp"
#include "tcal/simulate.hpp"
#include "test_support.hpp"

using namespace tcal;
using namespace tcal::fine_detail;

namespace {

std::vector<TruePose> poses(std::mt19937_64& rng, int n, double el_lo, double el_hi) {
  std::vector<TruePose> out;
  for (int k = 0; k < n; ++k)
    out.push_back({{test::uniform(rng, 0, 360), test::uniform(rng, -2.5, 2.5),
                    test::uniform(rng, -2.5, 2.5)},
                   {test::uniform(rng, 0, 360), test::uniform(rng, el_lo, el_hi)}});
  return out;
}

std::vector<Sighting> sightings(const Calibration& truth, const std::vector<TruePose>& ps,
                                const NoiseModel& noise, std::mt19937_64& rng) {
  std::vector<Sighting> s;
  for (std::size_t k = 0; k < ps.size(); ++k)
    s.push_back(simulate_sighting(truth, ps[k], noise, rng, std::to_string(k + 1)));
  return s;
}

double rms_error(const Calibration& cal, const std::vector<Sighting>& v,
                 const std::vector<TruePose>& truth) {
  double s = 0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const PointingError e = pointing_error(display(cal, v[k].attitude, *v[k].encoder), truth[k].target_n);
    s += e.total_deg * e.total_deg;
  }
  return std::sqrt(s / v.size());
}

Calibration axis_truth(std::mt19937_64& rng) {
  Calibration truth;
  truth.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
  truth.mount[MountTerm::IE] = deg_to_rad(0.05);
  truth.mount[MountTerm::CA] = deg_to_rad(0.03);
  truth.mount[MountTerm::NPAE] = deg_to_rad(0.02);
  return truth;
}

}  // namespace

TEST(FineSelect, LeaveOneOutErrorEqualsRefitsWithoutEachSighting) {
  // PRESS from the hat matrix against the definition: refit without each
  // sighting (its whitening held) and take its residual under that fit.
  std::mt19937_64 rng(test::kSeed + 240);
  const Calibration truth = axis_truth(rng);
  const auto s = sightings(truth, poses(rng, 25, 5, 70), NoiseModel{}, rng);
  FineOptions opt;
  opt.robust = false;
  opt.estimate_noise = false;
  FineProblem prob(prepare(s, opt.noise), opt.noise);
  const ObsList& obs = prob.sightings();
  FreeSet fitted;
  fitted.terms[static_cast<int>(MountTerm::IE)] = true;
  fitted.terms[static_cast<int>(MountTerm::CA)] = true;
  const Fit f = run_fit(prob, opt, fitted, true);
  prob.whiten(f.p, f.scale);
  const double hat = leave_one_out(obs, f, INFINITY).sum();
  double brute = 0, brute_angle2 = 0;
  for (std::size_t k = 0; k < obs.size(); ++k) {
    std::vector<bool> mask(obs.size(), true);
    mask[k] = false;
    Params p = f.p;
    ASSERT_TRUE(solve(prob, mask, fitted, false, p, nullptr).converged());
    const Eigen::Vector2d r = residual_of(obs[k], p.R(), p.terms);
    brute += (obs[k].W() * r).squaredNorm();
    brute_angle2 += r.squaredNorm();
  }
  // The pointing error on the sky of each sighting left out, as
  // fit.held_out_rms_deg reports it.
  const LeaveOneOut loo = leave_one_out(obs, f, INFINITY);
  EXPECT_EQ(loo.inliers, obs.size());
  EXPECT_NEAR(loo.rms_rad() / std::sqrt(brute_angle2 / obs.size()), 1.0, 0.01);
  // First order in the parameters' change without one sighting (about
  // σ/√n): agreement to a per cent, where leaving no sighting out (χ²)
  // differs by 2u/n ≈ 40 %.
  EXPECT_NEAR(hat / brute, 1.0, 0.01);
  EXPECT_GT(brute / f.chi2, 1.2);
  // A sighting's capped length is capped.
  EXPECT_LE(leave_one_out(obs, f, 0.5).sum(), 0.5 * static_cast<double>(obs.size()) + 1e-12);
}

TEST(FineSelect, ATermPriorGivesTheGaussianPosterior) {
  // One term told with a prior of σ_p: to first order the posterior mode
  // is the data's estimate x̂ shrunk by σ_p²/(σ_p² + σ_d²) towards the seed
  // and its σ is (σ_p⁻² + σ_d⁻²)^(-1/2), σ_d the data's own σ of the term.
  std::mt19937_64 rng(test::kSeed + 241);
  Calibration truth = axis_truth(rng);
  const auto s = sightings(truth, poses(rng, 30, 5, 70), NoiseModel{}, rng);
  FineOptions ls;
  ls.terms = TermSelection::list;
  ls.term_list[static_cast<int>(MountTerm::IE)] = true;
  ls.term_list[static_cast<int>(MountTerm::NPAE)] = true;
  ls.estimate_noise = false;
  const FineResult d = fine_calibrate(s, ls);
  const double x = d.calibration.mount[MountTerm::NPAE];
  const double sd = d.term_sigma_rad(MountTerm::NPAE);
  ASSERT_GT(sd, 0);
  for (const double k : {0.3, 1.0, 3.0}) {
    FineOptions pr = ls;
    const double sp = k * sd;
    pr.term_prior_deg[static_cast<int>(MountTerm::NPAE)] = rad_to_deg(sp);
    const FineResult r = fine_calibrate(s, pr);
    const double shrink = sp * sp / (sp * sp + sd * sd);
    EXPECT_NEAR(r.calibration.mount[MountTerm::NPAE], shrink * x, 0.02 * std::abs(x) + 1e-3 * sd)
        << "prior " << k << " σ_d";
    EXPECT_NEAR(r.term_sigma_rad(MountTerm::NPAE), 1 / std::sqrt(1 / (sp * sp) + 1 / (sd * sd)),
                0.02 * sd)
        << "prior " << k << " σ_d";
    EXPECT_EQ(r.term_prior_dominates[static_cast<int>(MountTerm::NPAE)], k < 1.0);
    EXPECT_NEAR(r.term_prior_deg[static_cast<int>(MountTerm::NPAE)], rad_to_deg(sp), 1e-15);
  }
  // Centred on the seed: a prior far tighter than the data holds the seed.
  FineOptions tight = ls;
  tight.mount_seed[MountTerm::NPAE] = deg_to_rad(0.01);
  tight.term_prior_deg[static_cast<int>(MountTerm::NPAE)] = rad_to_deg(1e-3 * sd);
  EXPECT_NEAR(fine_calibrate(s, tight).calibration.mount[MountTerm::NPAE], deg_to_rad(0.01), 1e-3 * sd);
}

TEST(FineSelect, TermPriorSyntax) {
  std::array<double, kMountTermCount> p = FineOptions{}.term_prior_deg;
  std::array<bool, kMountTermCount> seen{};
  parse_term_prior("CA=0.05", p, seen, "--term-prior");
  parse_term_prior("TX=none", p, seen, "--term-prior");
  EXPECT_EQ(p[static_cast<int>(MountTerm::CA)], 0.05);
  EXPECT_TRUE(std::isinf(p[static_cast<int>(MountTerm::TX)]));
  EXPECT_TRUE(std::isnan(p[static_cast<int>(MountTerm::IE)]));
  for (const char* bad : {"CA=0.05", "XX=1", "NPAE", "NPAE=0", "NPAE=-1", "NPAE=91", "NPAE=nan",
                          "NPAE=1e", "NPAE=+-1", "NPAE="})
    EXPECT_THROW(parse_term_prior(bad, p, seen, "--term-prior"), InputError) << bad;
}

TEST(FineSelect, LookAlikePhysicalTermsAreFittedTogether) {
  // Truth IE, CA and NPAE, 60 sightings at 5–70°, sensors five times better than the
  // default profile the fit is told: CA and NPAE each stand below the
  // selection's bar beside the rotation (correlation ≈ 0.95) but together
  // clearly; left out, IE and the rotation absorb them and the pointing at
  // other attitudes suffers. The default must fit them and point at
  // verification sightings as well as the true terms do.
  std::mt19937_64 rng(test::kSeed + 242);
  const NoiseModel sensors = NoiseModel{}.scaled(0.2, 0.2);
  double e_default = 0, e_told = 0, e_ie = 0;
  int together = 0;
  constexpr int kCampaigns = 8;
  for (int c = 0; c < kCampaigns; ++c) {
    const Calibration truth = axis_truth(rng);
    const auto s = sightings(truth, poses(rng, 60, 5, 70), sensors, rng);
    const auto vp = poses(rng, 40, 5, 70);
    const auto v = sightings(truth, vp, sensors, rng);
    FineOptions dflt;
    dflt.terms = TermSelection::automatic;
    FineOptions told = dflt, ie = dflt;
    told.terms = ie.terms = TermSelection::list;
    for (MountTerm t : {MountTerm::IE, MountTerm::CA, MountTerm::NPAE})
      told.term_list[static_cast<int>(t)] = true;
    ie.term_list[static_cast<int>(MountTerm::IE)] = true;
    const FineResult r = fine_calibrate(s, dflt);
    together += r.terms_fitted[static_cast<int>(MountTerm::CA)] &&
                r.terms_fitted[static_cast<int>(MountTerm::NPAE)];
    e_default += std::pow(rms_error(r.calibration, v, vp), 2);
    e_told += std::pow(rms_error(fine_calibrate(s, told).calibration, v, vp), 2);
    e_ie += std::pow(rms_error(fine_calibrate(s, ie).calibration, v, vp), 2);
  }
  EXPECT_GE(together, kCampaigns / 2);
  EXPECT_LT(std::sqrt(e_default / e_told), 1.08);  // 1.051 now; 1.117 without fitting them together
  EXPECT_GT(std::sqrt(e_ie / e_told), 1.08);  // what the default avoids
}

TEST(FineSelect, APriorLetsTheSightingsLeaveATermUndetermined) {
  // Every sighting at one elevation, the mount level: TF (cos E) is IE
  // there. Told IE and TF, the fit is refused (rank-deficient); with a
  // prior on TF the posterior is determined, TF stays near its seed and its
  // σ is the prior's.
  std::mt19937_64 rng(test::kSeed + 243);
  Calibration truth;  // T_i_t identity: the encoder elevation is the target's
  truth.mount[MountTerm::IE] = deg_to_rad(0.02);
  std::vector<TruePose> ps;
  for (int k = 0; k < 40; ++k)
    ps.push_back({{test::uniform(rng, 0, 360), 0, 0}, {test::uniform(rng, 0, 360), 10}});
  const auto s = sightings(truth, ps, NoiseModel{}, rng);
  FineOptions told;
  told.terms = TermSelection::list;
  told.term_list[static_cast<int>(MountTerm::IE)] = true;
  told.term_list[static_cast<int>(MountTerm::TF)] = true;
  EXPECT_THROW(fine_calibrate(s, told), ModelError);
  told.term_prior_deg[static_cast<int>(MountTerm::TF)] = 0.01;
  const FineResult r = fine_calibrate(s, told);
  EXPECT_LT(std::abs(rad_to_deg(r.calibration.mount[MountTerm::TF])), 0.03);
  EXPECT_TRUE(r.term_prior_dominates[static_cast<int>(MountTerm::TF)]);
  EXPECT_LE(r.term_sigma_rad(MountTerm::TF), deg_to_rad(0.01) * (1 + 1e-9));
  // IE + TF cos E is what the sightings determine.
  EXPECT_NEAR(r.calibration.mount[MountTerm::IE] +
                  r.calibration.mount[MountTerm::TF] * std::cos(deg_to_rad(10.0)),
              deg_to_rad(0.02), deg_to_rad(0.002));
}

TEST(FineSelect, TheReviewRarelyAddsTermsToAMountWithout) {
  // No mount errors: the physical terms together must not be taken on a
  // gain the noise explains (one standard error; taking any gain took
  // them in 13 % of such campaigns).
  std::mt19937_64 rng(test::kSeed + 244);
  int added = 0, reviewed = 0;
  for (int c = 0; c < 40; ++c) {
    Calibration truth;
    truth.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
    const auto s = sightings(truth, poses(rng, 30, 5, 70), NoiseModel{}, rng);
    FineOptions dflt;
    dflt.terms = TermSelection::automatic;
    const FineResult r = fine_calibrate(s, dflt);
    if (!r.model_review) continue;
    ++reviewed;
    added += r.model_review->took_all_physical;
    EXPECT_EQ(r.model_review->took_all_physical,
              r.model_review->gain > r.model_review->gain_sigma);
  }
  EXPECT_GE(reviewed, 35);
  EXPECT_LE(added, 2);
}

// The score test (fine_terms.cpp) predicts a candidate's χ² from one
// Gauss–Newton step of the augmented normal equations; on a model linear
// near the fit that is the χ² of the fit with the candidate, to far better
// than the decrease it predicts. Held against those fits for every harmonic
// the selection scored and did not fit.
TEST(FineSelect, TheScoreTestPredictsTheChi2OfTheFitWithTheCandidate) {
  std::mt19937_64 rng(test::kSeed + 250);
  Calibration truth;
  truth.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
  truth.mount[MountTerm::IE] = deg_to_rad(0.05);
  const auto s = sightings(truth, poses(rng, 400, 3, 70), NoiseModel{}, rng);
  FineOptions opt;
  opt.robust = false;
  opt.estimate_noise = false;
  opt.terms = TermSelection::automatic;
  const FineResult sel = fine_calibrate(s, opt);
  for (int t = 0; t < kMountTermCount; ++t)
    ASSERT_FALSE(sel.terms_fitted[t] && kMountTermTable[t].family == TermFamily::harmonic);
  int checked = 0;
  for (const std::string& row : sel.term_selection_log) {
    if (row.find("(score test)") == std::string::npos || row.find("degenerate") != std::string::npos)
      continue;
    const std::string name = row.substr(1, row.find(':') - 1);
    const auto t = mount_term_from_name(name);
    ASSERT_TRUE(t) << row;
    if (kMountTermTable[static_cast<int>(*t)].family != TermFamily::harmonic) continue;
    const double predicted = std::stod(row.substr(row.find("chi2 ") + 5));
    const double decrease = sel.chi2 - predicted;
    if (!(decrease > 1.0)) continue;  // too small to tell a halved decrease
    FineOptions with = opt;
    with.terms = TermSelection::list;
    with.term_list = sel.terms_fitted;
    with.term_list[static_cast<int>(*t)] = true;
    const FineResult fit = fine_calibrate(s, with);
    EXPECT_NEAR(predicted, fit.chi2, 0.02 * decrease + 0.01) << row;
    ++checked;
  }
  EXPECT_GE(checked, 2);
}
