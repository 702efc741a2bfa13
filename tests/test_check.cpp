// tcal check and tcal compare (check.hpp, issue 29) against independent
// references: table values of the χ² and F quantiles, the χ² of pure
// tracking noise from display() and pointing_error(), simulated truths moved
// by known steps, the null false-alarm rate within binomial bounds, and a
// calibration compared with itself and with its truth.
//
// Conventions: degrees at the interface, rotation steps δθ in frame t with
// T = exp([δθ]×) T̂ (parameter_block.hpp).
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>
#include <string>

#include "tcal/angle.hpp"
#include "tcal/calibration_file.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/campaign.hpp"
#include "tcal/check.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/pointing.hpp"

using namespace tcal;

namespace {

CampaignConfig config(int sightings, int verification) {
  CampaignConfig c = read_campaign_config(std::nullopt);
  c.sightings = sightings;
  c.verification = verification;
  return c;
}

/// A calibration as `tcal fine` writes it, read back from its text.
struct Stored {
  Calibration cal;
  StoredUncertainty u;
};
Stored calibrate(const std::vector<Sighting>& s, const CampaignConfig& cfg,
                 const std::vector<MountTerm>& terms = {}) {
  FineOptions fo;
  fo.noise = cfg.noise;
  fo.terms = terms.empty() ? TermSelection::none : TermSelection::list;
  for (MountTerm t : terms) fo.term_list[static_cast<std::size_t>(t)] = true;
  const FineResult r = fine_calibrate(s, fo);
  const std::string text = calibration_to_json(fine_calibration_file(
      r, fo, s.size(), Provenance{"fine", "test", "", "2026-12-22T00:00:00Z"}));
  Stored out{parse_calibration(text, "test.json"), {}};
  out.u = stored_uncertainty(out.cal, "test.json", text);
  return out;
}

/// exp([d]×) for d in degrees.
Eigen::Matrix3d rotation_deg(const Eigen::Vector3d& d_deg) {
  const Eigen::Vector3d d = d_deg * deg_to_rad(1.0);
  return d.norm() > 0 ? Eigen::AngleAxisd(d.norm(), d.normalized()).toRotationMatrix()
                      : Eigen::Matrix3d::Identity();
}

/// δθ (deg) with A = exp([δθ]×) B.
Eigen::Vector3d rotation_between_deg(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B) {
  const Eigen::AngleAxisd aa(A * B.transpose());
  return rad_to_deg(aa.angle()) * aa.axis();
}

const CheckParameter& param(const CheckResult& r, const std::string& name) {
  for (const auto& p : r.correction)
    if (p.name == name) return p;
  throw std::logic_error("no parameter " + name);
}

}  // namespace

TEST(CheckDistributions, TableValues) {
  // Upper 5 % points (Abramowitz & Stegun table 26.8 / 26.9).
  EXPECT_NEAR(chi2_quantile_upper(0.05, 1), 3.84146, 1e-5);
  EXPECT_NEAR(chi2_quantile_upper(0.05, 3), 7.81473, 1e-5);
  EXPECT_NEAR(chi2_quantile_upper(0.05, 12), 21.0261, 1e-4);
  EXPECT_NEAR(chi2_quantile_upper(0.05, 100), 124.342, 1e-3);
  EXPECT_NEAR(chi2_upper_tail(21.0261, 12), 0.05, 1e-6);
  // χ² with 2 dof: exp(−x/2).
  EXPECT_NEAR(chi2_upper_tail(5.0, 2), std::exp(-2.5), 1e-14);
  EXPECT_NEAR(f_quantile_upper(0.05, 10, 20), 2.3479, 1e-4);
  EXPECT_NEAR(f_quantile_upper(0.05, 12, 24), 2.1834, 1e-4);
  // F(1, n) is t_n²: t_{0.975, 10} = 2.228139.
  EXPECT_NEAR(f_quantile_upper(0.05, 1, 10), 2.228139 * 2.228139, 1e-4);
  // F(d1, ∞) is χ²_d1 / d1.
  EXPECT_NEAR(f_upper_tail(21.0261 / 12, 12, 1e9), 0.05, 1e-5);
  EXPECT_NEAR(f_upper_tail(21.0261 / 12, 12, std::numeric_limits<double>::infinity()), 0.05, 1e-6);
}

TEST(Check, ChiSquareOfTrackingNoiseMatchesDisplayErrors) {
  // Only the tracker's error, isotropic on the sky, and a calibration taken
  // as exact: the χ² is Σ (pointing error / σ)², from the public display().
  CampaignConfig cfg = config(12, 8);
  cfg.noise = NoiseModel{0, 0, 0, 0.01, 0, 0, 0};
  const Campaign c = simulate_campaign(cfg, 7);
  Calibration cal = cfg.truth;
  cal.extra = nlohmann::json::object();
  cal.extra["noise_model"] = to_json(cfg.noise);
  const StoredUncertainty u = stored_uncertainty(cal, "truth.json");
  EXPECT_EQ(u.noise_source, "noise_model");
  const CheckResult r = check_calibration(cal, u, c.verification.sightings);
  double ref = 0;
  for (const Sighting& s : c.verification.sightings) {
    const double e = pointing_error(display(cal, s.attitude, *s.encoder), *s.target_n).total_deg;
    ref += (e / 0.01) * (e / 0.01);
  }
  EXPECT_NEAR(r.chi2, ref, 1e-6 * ref);
  EXPECT_EQ(r.dof, 16);
  EXPECT_EQ(r.statistic, "chi2");
  EXPECT_NEAR(r.threshold, chi2_quantile_upper(0.05, 16), 1e-9);
  // The stored covariance is zero: nothing of it can move, the extra IE can.
  EXPECT_NEAR(param(r, "rot_x").moved, 0.0, 1e-15);
  EXPECT_FALSE(param(r, "IE").stored);
}

TEST(Check, NullFalseAlarmRateWithinBinomialBounds) {
  // 200 campaigns: a 12-sighting calibration, then 6 fresh sightings of
  // the same truth. At the 5 % level 10 alarms are expected; the binomial
  // 0.999 bounds for n = 200 are 2 … 21.
  const CampaignConfig cfg = config(12, 6);
  int alarms = 0;
  constexpr int kRuns = 200;
  for (int k = 0; k < kRuns; ++k) {
    const Campaign c = simulate_campaign(cfg, 1000 + static_cast<unsigned>(k));
    const Stored st = calibrate(c.calibration.sightings, cfg);
    const CheckResult r = check_calibration(st.cal, st.u, c.verification.sightings);
    ASSERT_EQ(r.dof, 12);
    alarms += !r.holds;
  }
  RecordProperty("alarms", alarms);
  EXPECT_GE(alarms, 2);
  EXPECT_LE(alarms, 21);
}

TEST(Check, StepInRotationIsRecoveredAndNamed) {
  // A 40-sighting calibration; the turntable then turns by 0.05° about t's
  // x axis. 40 new sightings: the test rejects, rot_x moved most, and the
  // sightings' own step equals the truth now minus the stored calibration
  // within 3σ of the sightings alone.
  const CampaignConfig cfg = config(40, 40);
  const Campaign c = simulate_campaign(cfg, 11);
  const Stored st = calibrate(c.calibration.sightings, cfg);
  CampaignConfig moved = cfg;
  moved.truth.T_i_t = rotation_deg({0.05, 0, 0}) * cfg.truth.T_i_t;
  const Campaign after = simulate_campaign(moved, 12);
  const CheckResult r = check_calibration(st.cal, st.u, after.verification.sightings);
  EXPECT_FALSE(r.holds);
  EXPECT_LT(r.p_value, 1e-6);
  ASSERT_TRUE(r.moved_most);
  EXPECT_EQ(r.correction[*r.moved_most].name, "rot_x");
  const Eigen::Vector3d actual = rotation_between_deg(moved.truth.T_i_t, st.cal.T_i_t);
  const char* names[3] = {"rot_x", "rot_y", "rot_z"};
  for (int i = 0; i < 3; ++i) {
    const CheckParameter& p = param(r, names[i]);
    ASSERT_TRUE(p.step) << names[i];
    EXPECT_NEAR(*p.step, actual[i], 3 * *p.step_data_sigma) << names[i];
    EXPECT_GT(*p.step_sigma, *p.step_data_sigma);
  }
  // The posterior moves towards the step, shrunk by the stored prior.
  const CheckParameter& x = param(r, "rot_x");
  EXPECT_GT(x.moved, 0.0);
  EXPECT_LT(x.moved, *x.step + 3 * x.sigma);
  EXPECT_GT(x.z, 5.0);
  // The pointing now: the shift is about the step.
  EXPECT_GT(r.pointing_shift_rms_deg, 0.01);
  EXPECT_TRUE(r.domain_from_file);
}

TEST(Check, StepInElevationIndexIsNamed) {
  const CampaignConfig cfg = config(40, 40);
  const Campaign c = simulate_campaign(cfg, 21);
  const Stored st = calibrate(c.calibration.sightings, cfg);
  CampaignConfig moved = cfg;
  moved.truth.mount[MountTerm::IE] += deg_to_rad(0.05);
  const Campaign after = simulate_campaign(moved, 22);
  const CheckResult r = check_calibration(st.cal, st.u, after.verification.sightings);
  EXPECT_FALSE(r.holds);
  ASSERT_TRUE(r.moved_most);
  EXPECT_EQ(r.correction[*r.moved_most].name, "IE");
  const CheckParameter& ie = param(r, "IE");
  ASSERT_TRUE(ie.step);
  EXPECT_NEAR(*ie.step, 0.05, 3 * *ie.step_data_sigma);
}

TEST(Check, RefusesTooFewSightingsAndCoarse) {
  const CampaignConfig cfg = config(12, 3);
  const Campaign c = simulate_campaign(cfg, 5);
  const Stored st = calibrate(c.calibration.sightings, cfg);
  std::vector<Sighting> two(c.verification.sightings.begin(), c.verification.sightings.begin() + 2);
  EXPECT_THROW(check_calibration(st.cal, st.u, two), InputError);
  Calibration coarse = st.cal;
  coarse.kind = CalibrationKind::coarse;
  EXPECT_THROW(check_calibration(coarse, st.u, c.verification.sightings), InputError);
  EXPECT_NO_THROW(check_calibration(st.cal, st.u, c.verification.sightings));
}

TEST(Check, MalformedCovarianceNamesLineAndColumn) {
  const std::string text =
      "{\"format\": \"tcal-calibration\", \"version\": 1, \"kind\": \"fine\",\n"
      " \"T_i_t\": [[1,0,0],[0,1,0],[0,0,1]],\n"
      " \"covariance\": {\"parameters\": [\"rot_x\", \"rot_y\", \"rot_z\"],\n"
      "   \"matrix\": [[1,0,0],[0,1,0]]}}\n";
  const Calibration cal = parse_calibration(text, "bad.json");
  try {
    stored_uncertainty(cal, "bad.json", text);
    FAIL() << "accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "bad.json");
    EXPECT_EQ(e.line(), 4u);
    EXPECT_GT(e.column(), 0u);
    EXPECT_NE(std::string(e.what()).find("3×3"), std::string::npos) << e.what();
  }
  const std::string unknown =
      "{\"format\": \"tcal-calibration\", \"version\": 1, \"kind\": \"fine\",\n"
      " \"T_i_t\": [[1,0,0],[0,1,0],[0,0,1]],\n"
      " \"covariance\": {\"parameters\": [\"rot_x\", \"rot_y\", \"rot_w\"], \"matrix\": []}}\n";
  EXPECT_THROW(stored_uncertainty(parse_calibration(unknown, "u.json"), "u.json", unknown),
               InputError);
}

TEST(Compare, WithItselfEverythingIsZero) {
  const CampaignConfig cfg = config(30, 3);
  const Campaign c = simulate_campaign(cfg, 31);
  const Stored st = calibrate(c.calibration.sightings, cfg, {MountTerm::IE});
  ASSERT_EQ(st.u.names.size(), 4u);
  const CompareResult r = compare_calibrations(st.cal, st.u, st.cal, st.u);
  EXPECT_EQ(r.chi2, 0.0);
  EXPECT_EQ(r.dof, 4);
  EXPECT_TRUE(r.consistent);
  for (const auto& p : r.parameters) {
    EXPECT_EQ(p.diff, 0.0) << p.name;
    ASSERT_TRUE(p.z) << p.name;
    EXPECT_EQ(*p.z, 0.0) << p.name;
    EXPECT_GT(p.sigma, 0.0);
  }
  EXPECT_EQ(r.pointing_max_deg, 0.0);
  EXPECT_TRUE(r.domain_from_file);
}

TEST(Compare, AgainstTruthIsTheMahalanobisDistanceOfTheRotationError) {
  // B is the truth (no covariance): χ² = dᵀ C_A⁻¹ d with d from Eigen's
  // angle-axis and C_A from the file, and the largest pointing difference
  // is at most the rotation angle and at least its part about the LOS axes.
  const CampaignConfig cfg = config(20, 3);
  const Campaign c = simulate_campaign(cfg, 41);
  const Stored st = calibrate(c.calibration.sightings, cfg);
  Calibration truth = cfg.truth;
  truth.extra = nlohmann::json::object();
  const StoredUncertainty ut = stored_uncertainty(truth, "truth.json");
  const CompareResult r = compare_calibrations(st.cal, st.u, truth, ut);
  const Eigen::Vector3d d = rotation_between_deg(st.cal.T_i_t, truth.T_i_t);
  ASSERT_EQ(st.u.names, (std::vector<std::string>{"rot_x", "rot_y", "rot_z"}));
  // (with the calibration's excluded sightings counted, as check does)
  const double ref = d.dot((r.excluded_scale[0] * st.u.covariance).ldlt().solve(d));
  EXPECT_EQ(r.excluded_scale[1], 1.0);
  EXPECT_NEAR(r.chi2, ref, 1e-8 * ref);
  EXPECT_EQ(r.dof, 3);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.parameters[static_cast<std::size_t>(i)].diff, d[i], 1e-12);
    EXPECT_NEAR(r.parameters[static_cast<std::size_t>(i)].sigma, std::sqrt(st.u.covariance(i, i)),
                1e-15);
  }
  EXPECT_LE(r.pointing_max_deg, d.norm() * (1 + 1e-9));
  EXPECT_GT(r.pointing_max_deg, 0.0);
}

TEST(Compare, TwoIndependentCalibrationsOfOneTruth) {
  // χ² under C_A + C_B over 100 pairs: its mean is the dof (3) within
  // 4σ (σ of the mean √(2·3/100)); the variance factors estimated from 12
  // sightings each make it a little heavier-tailed, not biased much.
  const CampaignConfig cfg = config(30, 3);
  double sum = 0;
  constexpr int kPairs = 100;
  for (int k = 0; k < kPairs; ++k) {
    const Stored a = calibrate(
        simulate_campaign(cfg, 500 + 2 * static_cast<unsigned>(k)).calibration.sightings, cfg);
    const Stored b = calibrate(
        simulate_campaign(cfg, 501 + 2 * static_cast<unsigned>(k)).calibration.sightings, cfg);
    const CompareResult r = compare_calibrations(a.cal, a.u, b.cal, b.u);
    ASSERT_EQ(r.dof, 3);
    sum += r.chi2;
  }
  const double mean = sum / kPairs;
  RecordProperty("mean_chi2", std::to_string(mean));
  EXPECT_NEAR(mean, 3.0, 4 * std::sqrt(6.0 / kPairs) + 0.3);
}

TEST(Check, VarianceComponentsGiveSatterthwaitesNoiseDof) {
  // 200 sightings of two targets: the fit estimates the INS and line-of-
  // sight factors apart, and the check's ν lies between the smaller group
  // redundancy and the total (equal to the total when the shares follow the
  // redundancies).
  CampaignConfig cfg = config(200, 10);
  cfg.targets = {CampaignTarget{20.0, 3000.0, 100.0}, CampaignTarget{200.0, 800.0, 50.0}};
  const Campaign c = simulate_campaign(cfg, 9);
  const Stored st = calibrate(c.calibration.sightings, cfg);
  ASSERT_EQ(st.u.noise_method, "variance components");
  const double lo = std::min(st.u.redundancy[0], st.u.redundancy[1]);
  const double total = st.u.redundancy[0] + st.u.redundancy[1] + st.u.position_redundancy;
  const CheckResult r = check_calibration(st.cal, st.u, c.verification.sightings);
  EXPECT_EQ(r.statistic, "F");
  EXPECT_GE(r.noise_dof, lo);
  EXPECT_LE(r.noise_dof, total * (1 + 1e-12));
  EXPECT_NEAR(r.threshold_chi2, r.threshold * r.dof, 1e-9);
  EXPECT_NEAR(r.p_value, f_upper_tail(r.chi2 / r.dof, r.dof, r.noise_dof), 1e-12);
}

// The calibration's excluded sightings, each counted at the exclusion
// threshold c in its noise scale (docs/in-service.md): the variance factors
// and the stored covariance scale by s = (ν + m c)/(ν + 2m), so χ² divides
// by s exactly, and the noise's degrees of freedom grow by (ν + 2m)/ν.
TEST(Check, ExcludedSightingsScaleTheNoiseAsDocumented) {
  const CampaignConfig cfg = config(12, 8);
  const Campaign c = simulate_campaign(cfg, 31);
  Stored st = calibrate(c.calibration.sightings, cfg);
  ASSERT_EQ(st.u.noise_source, "noise_estimation");
  st.u.excluded = 2;
  const bool common = st.u.noise_method.rfind("common factor", 0) == 0;
  const double nu = common ? st.u.redundancy[1]
                           : st.u.redundancy[0] + st.u.redundancy[1] + st.u.position_redundancy;
  ASSERT_GT(nu, 0.0) << st.u.noise_method;
  const double cut = FineOptions{}.outlier_chi2, m = 2;
  const double s = (nu + m * cut) / (nu + 2 * m);
  CheckOptions plain;
  plain.count_excluded = false;
  const CheckResult counted = check_calibration(st.cal, st.u, c.verification.sightings);
  const CheckResult as_is = check_calibration(st.cal, st.u, c.verification.sightings, plain);
  EXPECT_NEAR(counted.excluded_scale, s, 1e-12);
  EXPECT_EQ(as_is.excluded_scale, 1.0);
  EXPECT_NEAR(as_is.chi2 / counted.chi2, s, 1e-9 * s);
  EXPECT_NEAR(counted.noise_dof / as_is.noise_dof, (nu + 2 * m) / nu, 1e-9);
}
