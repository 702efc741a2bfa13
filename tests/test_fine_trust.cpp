// Issue 17: a default that is right without being told the noise, refuses
// data no calibration can come from, and reports an honest uncertainty.
// References are simulated truths and χ² distributions, never the code
// under test.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <Eigen/Geometry>
#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/pointing.hpp"
#include "tcal/simulate.hpp"
#include "test_support.hpp"

using namespace tcal;

namespace {

NoiseModel scaled_noise(double f) { return NoiseModel{}.scaled(f, f); }

struct Campaign {
  Calibration truth;
  std::vector<Sighting> s;
  std::vector<TruePose> vposes;
};

/// Several targets up to 20° (so the rotation is well conditioned), true
/// noise = NoiseModel's defaults.
Campaign campaign(std::mt19937_64& rng, int n) {
  Campaign c;
  c.truth.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
  const auto poses = field_poses(rng, n, test::uniform(rng, 0, 360), 3.0, 3, 20.0);
  for (int k = 0; k < n; ++k)
    c.s.push_back(simulate_sighting(c.truth, poses[k], NoiseModel{}, rng, std::to_string(k + 1)));
  c.vposes = field_poses(rng, 20, poses[0].target_n.az_deg, 3.0, 3, 20.0);
  return c;
}

/// Rotation error δθ with T_true = exp([δθ]×) T_est (fine.hpp's convention).
Eigen::Vector3d rotation_error(const Eigen::Matrix3d& est, const Eigen::Matrix3d& truth) {
  const Eigen::AngleAxisd aa(truth * est.transpose());
  return aa.angle() * aa.axis();
}

std::string refusal(const std::vector<Sighting>& s, const FineOptions& o) {
  try {
    fine_calibrate(s, o);
  } catch (const ModelError& e) {
    return e.what();
  }
  return "accepted";
}

}  // namespace

TEST(FineTrust, PureNoiseIsRefused) {
  std::mt19937_64 rng(test::kSeed + 50);
  std::vector<Sighting> s;
  for (int k = 0; k < 30; ++k) {
    Sighting x;
    x.id = std::to_string(k + 1);
    x.attitude = test::random_attitude(rng, 5.0);
    x.encoder = AzElDeg{test::uniform(rng, 0, 360), test::uniform(rng, -5, 30)};
    x.target_n = AzElDeg{test::uniform(rng, 0, 360), test::uniform(rng, -5, 30)};
    s.push_back(x);
  }
  const std::string why = refusal(s, FineOptions{});
  EXPECT_NE(why.find("agree with no rotation"), std::string::npos) << why;
}

TEST(FineTrust, FrozenEncodersAreRefused) {
  std::mt19937_64 rng(test::kSeed + 51);
  std::vector<Sighting> s;
  for (int k = 0; k < 4; ++k) {  // the vehicle turns, the target stays: the LOS must turn too
    Sighting x;
    x.attitude = {90.0 * k, 0.5, -0.5};
    x.encoder = AzElDeg{12.0, 1.0};
    x.target_n = AzElDeg{5.0, 0.3};
    s.push_back(x);
  }
  const std::string why = refusal(s, FineOptions{});
  EXPECT_NE(why.find("never moved"), std::string::npos) << why;
}

TEST(FineTrust, MoreParametersThanNumbersAreRefused) {
  std::mt19937_64 rng(test::kSeed + 52);
  const Campaign c = campaign(rng, 2);
  FineOptions o;
  o.terms = TermSelection::list;
  for (MountTerm t : {MountTerm::IE, MountTerm::CA, MountTerm::NPAE, MountTerm::TF})
    o.term_list[static_cast<int>(t)] = true;
  EXPECT_NE(refusal(c.s, o).find("parameters cannot be estimated"), std::string::npos);
}

TEST(FineTrust, DegenerateRequestedTermsAreRefused) {
  // A level vehicle, every LOS exactly at the horizon: collimation (ΔA = CA
  // / cos E) is then an azimuth offset, exactly the rotation about t's z.
  std::mt19937_64 rng(test::kSeed + 53);
  std::vector<Sighting> s;
  for (int k = 0; k < 20; ++k) {
    Sighting x;
    x.id = std::to_string(k + 1);
    const double h = test::uniform(rng, 0, 360), e = test::uniform(rng, 0, 360);
    x.attitude = {h, 0.0, 0.0};
    x.encoder = AzElDeg{e, 0.0};
    x.target_n = AzElDeg{wrap_0_360_deg(h + e + test::uniform(rng, -1e-3, 1e-3)), 0.0};
    s.push_back(x);
  }
  FineOptions o;
  o.terms = TermSelection::list;
  o.term_list[static_cast<int>(MountTerm::CA)] = true;
  const std::string why = refusal(s, o);
  EXPECT_NE(why.find("do not determine"), std::string::npos) << why;
  EXPECT_NE(why.find("CA"), std::string::npos) << why;
  EXPECT_NE(why.find("rot_z"), std::string::npos) << why;
  // In auto, CA is never fitted there, and the fit goes on.
  FineOptions a;
  a.terms = TermSelection::automatic;
  EXPECT_FALSE(fine_calibrate(s, a).terms_fitted[static_cast<int>(MountTerm::CA)]);
}

TEST(FineTrust, WrongNoiseFiguresDoNotSpoilTheCalibration) {
  // The same campaigns calibrated with the true figures and with every
  // figure ×0.2 and ×5: with the scale estimated, the rotation error stays
  // that of the right figures; taken as given, too-small figures exclude
  // good sightings (the reference run shows the effect is real).
  double right2 = 0, small2 = 0, large2 = 0, given_small2 = 0;
  std::mt19937_64 rng(test::kSeed + 54);
  for (int k = 0; k < 40; ++k) {
    const Campaign c = campaign(rng, 15);
    auto err2 = [&](const NoiseModel& nm, bool estimate) {
      FineOptions o;
      o.noise = nm;
      o.estimate_noise = estimate;
      try {
        return rotation_error(fine_calibrate(c.s, o).calibration.T_i_t, c.truth.T_i_t).squaredNorm();
      } catch (const ModelError&) {
        return deg_to_rad(1.0) * deg_to_rad(1.0);  // refused: as bad as a 1° error
      }
    };
    right2 += err2(NoiseModel{}, true);
    small2 += err2(scaled_noise(0.2), true);
    large2 += err2(scaled_noise(5.0), true);
    given_small2 += err2(scaled_noise(0.2), false);
  }
  EXPECT_LT(std::sqrt(small2 / right2), 1.10);
  EXPECT_LT(std::sqrt(large2 / right2), 1.10);
  EXPECT_GT(std::sqrt(given_small2 / right2), 1.2);
}

TEST(FineTrust, RotationCovarianceIsHonestNees) {
  // NEES = δθᵀ C⁻¹ δθ follows χ²(3): mean 3 (σ of the mean over 150
  // campaigns ≈ √6/√150 = 0.2). A covariance ×4 gives 0.75, ÷4 gives 12.
  for (double told : {1.0, 5.0}) {
    std::mt19937_64 rng(test::kSeed + 55);
    double nees = 0;
    const int n = 150;
    for (int k = 0; k < n; ++k) {
      const Campaign c = campaign(rng, 15);
      FineOptions o;
      o.noise = scaled_noise(told);
      const FineResult r = fine_calibrate(c.s, o);
      const Eigen::Vector3d d = rotation_error(r.calibration.T_i_t, c.truth.T_i_t);
      nees += d.dot(r.rotation_covariance().ldlt().solve(d));
    }
    nees /= n;
    EXPECT_GT(nees, 2.3) << "noise told ×" << told;
    EXPECT_LT(nees, 3.9) << "noise told ×" << told;
  }
}

TEST(FineTrust, PredictedPointingSigmaMatchesTheObservedCalibrationError) {
  // The calibration part of the pointing error: the estimated and the true
  // calibration displayed from the same encoder readings (no sensor noise
  // in the comparison); its mean square over campaigns against the mean of
  // the predicted σ². A σ ×10 is far outside.
  std::mt19937_64 rng(test::kSeed + 56);
  double observed2 = 0, predicted2 = 0;
  for (int k = 0; k < 150; ++k) {
    const Campaign c = campaign(rng, 15);
    const FineResult r = fine_calibrate(c.s, FineOptions{});
    for (const Sighting& s : c.s) {
      const AzElDeg a = display(r.calibration, s.attitude, *s.encoder);
      const AzElDeg b = display(c.truth, s.attitude, *s.encoder);
      observed2 += std::pow(pointing_error(a, b).total_deg, 2) / c.s.size();
    }
    predicted2 += r.predicted_pointing_sigma_deg * r.predicted_pointing_sigma_deg;
  }
  const double ratio = std::sqrt(observed2 / predicted2);
  EXPECT_GT(ratio, 0.8);
  EXPECT_LT(ratio, 1.25);
}

TEST(FineTrust, Eq11ReportsAnHonestUncertainty) {
  // Eq. 11 on three sightings: its σ is not 0, and its NEES is of order 3.
  std::mt19937_64 rng(test::kSeed + 57);
  double nees = 0;
  int n = 0;
  for (int k = 0; k < 120; ++k) {
    const Campaign c = campaign(rng, 3);
    FineOptions o;
    o.method = FineMethod::paper;
    try {
      const FineResult r = fine_calibrate(c.s, o);
      ASSERT_GT(r.predicted_pointing_sigma_deg, 0.0);
      const Eigen::Vector3d d = rotation_error(r.calibration.T_i_t, c.truth.T_i_t);
      nees += d.dot(r.rotation_covariance().ldlt().solve(d));
      ++n;
    } catch (const ModelError&) {  // coplanar triples
    }
  }
  ASSERT_GT(n, 60);
  nees /= n;
  EXPECT_GT(nees, 1.8);
  EXPECT_LT(nees, 4.8);
}

TEST(FineTrust, NoSpuriousTermsOnAnIdealMount) {
  // Forward selection over the whole table on data of an ideal turntable:
  // the significance bar (3σ, Bonferroni over each family) keeps the
  // campaigns with a spurious term rare; BIC alone would add one in about
  // half of them.
  std::mt19937_64 rng(test::kSeed + 58);
  int spurious = 0;
  const int n = 40;
  for (int k = 0; k < n; ++k) {
    Calibration truth;
    truth.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
    std::vector<Sighting> s;
    for (int j = 0; j < 60; ++j)
      s.push_back(simulate_sighting(
          truth,
          {test::random_attitude(rng, 3.0), {test::uniform(rng, 0, 360), test::uniform(rng, 0, 60)}},
          NoiseModel{}, rng, "s"));
    FineOptions o;
    o.terms = TermSelection::automatic;
    const FineResult r = fine_calibrate(s, o);
    spurious += std::count(r.terms_fitted.begin(), r.terms_fitted.end(), true) > 0;
  }
  EXPECT_LE(spurious, 4) << spurious << " of " << n << " campaigns got a term the truth lacks";
}

TEST(FineTrust, ConsensusStartResistsAConsistentMinority) {
  // 12 sightings of the right target and 8 of a wrong one 5° away in
  // azimuth (consistent among themselves): least squares over all starts
  // between the two, the least-median consensus on the majority.
  std::mt19937_64 rng(test::kSeed + 59);
  const Campaign c = campaign(rng, 20);
  std::vector<Sighting> s = c.s;
  for (std::size_t k = 0; k < 8; ++k) s[k].target_n->az_deg = wrap_0_360_deg(s[k].target_n->az_deg + 5.0);
  const FineResult r = fine_calibrate(s, FineOptions{});
  EXPECT_LT(rad_to_deg(rotation_angle_between(r.calibration.T_i_t, c.truth.T_i_t)), 0.05);
  EXPECT_EQ(r.excluded, 8u);
}

TEST(FineTrust, TermsCovarianceIsHonestNees) {
  // The whole covariance of the terms block: NEES of (IE, CA, NPAE, TF)
  // follows χ²(4), mean 4 (σ of the mean over 120 campaigns ≈ 0.26).
  std::mt19937_64 rng(test::kSeed + 60);
  const MountTerm four[] = {MountTerm::IE, MountTerm::CA, MountTerm::NPAE, MountTerm::TF};
  std::vector<std::string> names;
  for (MountTerm t : four) names.push_back(mount_term_name(t));
  double nees = 0;
  const int n = 120;
  for (int k = 0; k < n; ++k) {
    Calibration truth;
    truth.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
    for (MountTerm t : four) truth.mount[t] = deg_to_rad(test::uniform(rng, -0.05, 0.05));
    std::vector<Sighting> s;
    for (int j = 0; j < 60; ++j)
      s.push_back(simulate_sighting(
          truth,
          {test::random_attitude(rng, 3.0), {test::uniform(rng, 0, 360), test::uniform(rng, 0, 70)}},
          NoiseModel{}, rng, "s"));
    FineOptions o;
    o.terms = TermSelection::list;
    for (MountTerm t : four) o.term_list[static_cast<int>(t)] = true;
    const FineResult r = fine_calibrate(s, o);
    Eigen::Vector4d d;
    for (int j = 0; j < 4; ++j) d[j] = rad_to_deg(r.calibration.mount[four[j]] - truth.mount[four[j]]);
    const Eigen::MatrixXd C = r.parameters.covariance_of(names);  // deg²
    nees += d.dot(C.ldlt().solve(d));
  }
  nees /= n;
  EXPECT_GT(nees, 3.2);
  EXPECT_LT(nees, 5.0);
}
