#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "../src/fine_fit.hpp"
#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/fine.hpp"
#include "tcal/pointing.hpp"
#include "tcal/simulate.hpp"
#include "test_support.hpp"

using namespace tcal;

namespace {
Calibration random_truth(std::mt19937_64& rng) {
  Calibration c;
  c.T_i_t = euler_to_matrix(test::random_euler(rng, 2.0));
  return c;
}

std::vector<Sighting> simulate(const Calibration& truth, const std::vector<TruePose>& poses,
                               const NoiseModel& nm, std::mt19937_64& rng) {
  std::vector<Sighting> s;
  for (std::size_t k = 0; k < poses.size(); ++k)
    s.push_back(simulate_sighting(truth, poses[k], nm, rng, std::to_string(k + 1)));
  return s;
}

NoiseModel zero_noise() {
  NoiseModel z;
  z.heading_deg = z.pitch_deg = z.roll_deg = z.tracking_deg = z.encoder_deg = z.target_angle_deg =
      0.0;
  return z;
}

/// Eq. 11 by Cramer's rule, independent of the library's Eigen inverse.
Eigen::Matrix3d eq11_by_cramer(const std::array<Eigen::Vector3d, 3>& t,
                               const std::array<Eigen::Vector3d, 3>& i) {
  Eigen::Matrix3d Mi;
  for (int k = 0; k < 3; ++k) Mi.col(k) = i[k];
  const double det = Mi.col(0).dot(Mi.col(1).cross(Mi.col(2)));
  Eigen::Matrix3d inv;
  inv.row(0) = Mi.col(1).cross(Mi.col(2)).transpose() / det;
  inv.row(1) = Mi.col(2).cross(Mi.col(0)).transpose() / det;
  inv.row(2) = Mi.col(0).cross(Mi.col(1)).transpose() / det;
  Eigen::Matrix3d Mt;
  for (int k = 0; k < 3; ++k) Mt.col(k) = t[k];
  return Mt * inv;
}
}  // namespace

TEST(Fine, Eq11MatchesDirectImplementation) {
  std::mt19937_64 rng(test::kSeed + 10);
  for (int k = 0; k < 200; ++k) {
    std::array<Eigen::Vector3d, 3> t, i;
    for (int j = 0; j < 3; ++j) {
      t[j] = direction_from_azel({test::uniform(rng, 0, 360), test::uniform(rng, -30, 30)});
      i[j] = direction_from_azel({test::uniform(rng, 0, 360), test::uniform(rng, -30, 30)});
    }
    const Eigen::Matrix3d a = eq11_matrix(t, i), b = eq11_by_cramer(t, i);
    EXPECT_LT((a - b).cwiseAbs().maxCoeff(), 1e-12 * std::max(1.0, b.cwiseAbs().maxCoeff()));
  }
}

TEST(Fine, NoiseFreeDataGiveTheTruthForEveryMethod) {
  std::mt19937_64 rng(test::kSeed + 11);
  const Calibration truth = random_truth(rng);
  const auto poses = field_poses(rng, 3, 239.712, 3.0, 3, 10.0);
  const auto s = simulate(truth, poses, zero_noise(), rng);
  for (FineMethod m : {FineMethod::paper, FineMethod::svd, FineMethod::ml}) {
    FineOptions o;
    o.method = m;
    const FineResult r = fine_calibrate(s, o);
    EXPECT_LT(rotation_angle_between(r.calibration.T_i_t, truth.T_i_t), 1e-10) << to_string(m);
  }
}

TEST(Fine, PaperMethodReportsOrthogonalityAndRefusesOtherCounts) {
  std::mt19937_64 rng(test::kSeed + 12);
  const Calibration truth = random_truth(rng);
  const auto s = simulate(truth, field_poses(rng, 4, 100.0, 3.0, 3, 10.0), NoiseModel{}, rng);
  FineOptions o;
  o.method = FineMethod::paper;
  EXPECT_THROW(fine_calibrate(s, o), ModelError);
  const std::vector<Sighting> three(s.begin(), s.begin() + 3);
  const FineResult r = fine_calibrate(three, o);
  ASSERT_TRUE(r.eq11_orthogonality_error.has_value());
  EXPECT_GT(*r.eq11_orthogonality_error, 1e-7);  // noisy data: eq. 11 is no rotation
  EXPECT_TRUE(is_rotation(r.calibration.T_i_t));
}

TEST(Fine, OneTargetNearTheHorizonStaysAccurate) {
  // The paper's field geometry: all INS-frame directions near one plane.
  std::mt19937_64 rng(test::kSeed + 13);
  double ml_err = 0, paper_err = 0;
  int trials = 30;
  for (int k = 0; k < trials; ++k) {
    const Calibration truth = random_truth(rng);
    const auto s = simulate(truth, field_poses(rng, 12, 239.712, 2.5), NoiseModel{}, rng);
    FineOptions o;
    const FineResult r = fine_calibrate(s, o);
    ml_err += std::pow(rad_to_deg(rotation_angle_between(r.calibration.T_i_t, truth.T_i_t)), 2);
    FineOptions p;
    p.method = FineMethod::paper;
    const std::vector<Sighting> three{s[0], s[4], s[8]};
    const FineResult rp = fine_calibrate(three, p);
    paper_err += std::pow(rad_to_deg(rotation_angle_between(rp.calibration.T_i_t, truth.T_i_t)), 2);
  }
  ml_err = std::sqrt(ml_err / trials);
  paper_err = std::sqrt(paper_err / trials);
  EXPECT_LT(ml_err, 0.05);
  EXPECT_GT(paper_err, 2 * ml_err);
}

TEST(Fine, ReportedSigmaCoversTheError68PercentOfTheTime) {
  std::mt19937_64 rng(test::kSeed + 14);
  int inside = 0, total = 0;
  for (int k = 0; k < 200; ++k) {
    const Calibration truth = random_truth(rng);
    const auto s = simulate(truth, field_poses(rng, 15, 40.0, 3.0, 3, 25.0), NoiseModel{}, rng);
    const FineResult r = fine_calibrate(s, FineOptions{});
    const EulerRad e = matrix_to_euler(r.calibration.T_i_t), t = matrix_to_euler(truth.T_i_t);
    const double err[3] = {e.alpha_rad - t.alpha_rad, e.beta_rad - t.beta_rad,
                           e.gamma_rad - t.gamma_rad};
    for (int a = 0; a < 3; ++a) {
      inside += std::abs(err[a]) < std::sqrt(r.angles_covariance(a, a));
      ++total;
    }
  }
  const double frac = double(inside) / total;
  EXPECT_GT(frac, 0.60);
  EXPECT_LT(frac, 0.76);
}

TEST(Fine, PlantedFalseTargetIsExcluded) {
  std::mt19937_64 rng(test::kSeed + 15);
  const Calibration truth = random_truth(rng);
  auto s = simulate(truth, field_poses(rng, 12, 239.712, 2.5, 2, 5.0), NoiseModel{}, rng);
  s[5].target_n->az_deg += 0.8;  // a pseudo-target, or a mistyped angle
  const FineResult r = fine_calibrate(s, FineOptions{});
  EXPECT_TRUE(r.residuals[5].outlier);
  EXPECT_EQ(r.excluded, 1u);
  const double err = rotation_angle_between(r.calibration.T_i_t, truth.T_i_t);
  EXPECT_LT(rad_to_deg(err), 0.05);
  FineOptions plain;
  plain.robust = false;
  const FineResult bad = fine_calibrate(s, plain);
  EXPECT_EQ(bad.excluded, 0u);
  EXPECT_GT(rotation_angle_between(bad.calibration.T_i_t, truth.T_i_t), err);
}

TEST(Fine, DegenerateDataAreRefusedOrWarned) {
  std::mt19937_64 rng(test::kSeed + 16);
  const Calibration truth = random_truth(rng);
  const TruePose pose{{10, 1, 1}, {239.712, -0.118}};
  std::vector<Sighting> same;
  for (int k = 0; k < 5; ++k) same.push_back(simulate_sighting(truth, pose, NoiseModel{}, rng, "s"));
  EXPECT_THROW(fine_calibrate(same, FineOptions{}), ModelError);
  EXPECT_THROW(fine_calibrate({same[0]}, FineOptions{}), ModelError);
  // Two headings 3° apart: accepted, with a weak-geometry warning.
  std::vector<Sighting> near = same;
  near.push_back(simulate_sighting(truth, {{13, 1, 1}, {239.712, -0.118}}, NoiseModel{}, rng, "n"));
  const FineResult r = fine_calibrate(near, FineOptions{});
  ASSERT_FALSE(r.warnings.empty());
  EXPECT_NE(r.warnings[0].find("weak geometry"), std::string::npos);
}

TEST(Fine, MountTermsAreRecoveredWithin3Sigma) {
  std::mt19937_64 rng(test::kSeed + 17);
  Calibration truth = random_truth(rng);
  const double arcmin = deg_to_rad(1.0 / 60);
  truth.mount[MountTerm::IE] = 4 * arcmin;
  truth.mount[MountTerm::CA] = -3 * arcmin;
  truth.mount[MountTerm::NPAE] = 5 * arcmin;
  truth.mount[MountTerm::TF] = 2 * arcmin;
  std::vector<TruePose> poses;
  // CA, NPAE and the heading part of T_i_t move the LOS on the sky by 1,
  // sin E and cos E: they separate only over a wide spread of elevations.
  for (int k = 0; k < 150; ++k)
    poses.push_back({{test::uniform(rng, 0, 360), test::uniform(rng, -3, 3), test::uniform(rng, -3, 3)},
                     {test::uniform(rng, 0, 360), test::uniform(rng, -10, 80)}});
  const auto s = simulate(truth, poses, NoiseModel{}, rng);
  const MountTerm four[] = {MountTerm::IE, MountTerm::CA, MountTerm::NPAE, MountTerm::TF};
  FineOptions o;
  o.terms = TermSelection::list;
  for (MountTerm t : four) o.term_list[static_cast<int>(t)] = true;
  const FineResult r = fine_calibrate(s, o);
  for (MountTerm t : four) {
    const double sigma = r.term_sigma_rad(t);
    EXPECT_GT(sigma, 0.0);
    EXPECT_LT(std::abs(r.calibration.mount[t] - truth.mount[t]), 3 * sigma) << mount_term_name(t);
  }
  FineOptions a;
  a.terms = TermSelection::automatic;
  const FineResult ra = fine_calibrate(s, a);
  for (MountTerm t : four) EXPECT_TRUE(ra.terms_fitted[static_cast<int>(t)]) << mount_term_name(t);

  Calibration ideal = truth;
  ideal.mount = MountModel{};
  const auto s0 = simulate(ideal, poses, NoiseModel{}, rng);
  const FineResult r0 = fine_calibrate(s0, a);
  for (int t = 0; t < kMountTermCount; ++t) EXPECT_FALSE(r0.terms_fitted[t]) << t;
}

namespace {
/// Sightings of a mount whose only error is `term` = `value_rad`, over full
/// azimuth and the elevation band [el_lo, el_hi].
std::vector<Sighting> one_term_campaign(MountTerm term, double value_rad, double el_lo,
                                        double el_hi, std::mt19937_64& rng, Calibration& truth) {
  truth = random_truth(rng);
  truth.mount[term] = value_rad;
  std::vector<TruePose> poses;
  for (int k = 0; k < 120; ++k)
    poses.push_back({{test::uniform(rng, 0, 360), test::uniform(rng, -3, 3), test::uniform(rng, -3, 3)},
                     {test::uniform(rng, 0, 360), test::uniform(rng, el_lo, el_hi)}});
  return simulate(truth, poses, NoiseModel{}, rng);
}
}  // namespace

TEST(Fine, AutomaticSelectionFindsTxAndHarmonicsWhenPresent) {
  const double arcmin = deg_to_rad(1.0 / 60);
  struct Case {
    MountTerm term;
    double el_lo, el_hi;
  };
  // Encoder eccentricity (k = 1 azimuth harmonic) with targets near the
  // horizon, as on a vehicle; TX and an elevation harmonic on a spread of
  // elevations, as on a telescope.
  for (const Case c : {Case{MountTerm::HASA, -2, 10}, Case{MountTerm::HACA2, -2, 10},
                       Case{MountTerm::TX, 15, 80}, Case{MountTerm::HZCA, 10, 80}}) {
    std::mt19937_64 rng(test::kSeed + 30 + static_cast<int>(c.term));
    Calibration truth;
    const auto s = one_term_campaign(c.term, 3 * arcmin, c.el_lo, c.el_hi, rng, truth);
    FineOptions a;
    a.terms = TermSelection::automatic;
    const FineResult r = fine_calibrate(s, a);
    EXPECT_TRUE(r.terms_fitted[static_cast<int>(c.term)]) << mount_term_name(c.term);
    const double sigma = r.term_sigma_rad(c.term);
    EXPECT_LT(std::abs(r.calibration.mount[c.term] - truth.mount[c.term]), 3 * sigma + 1e-12)
        << mount_term_name(c.term);
    const Parameter* p = r.parameters.find(mount_term_name(c.term));
    ASSERT_NE(p, nullptr);
    EXPECT_EQ(p->block, "mount");
    EXPECT_NEAR(p->value, rad_to_deg(r.calibration.mount[c.term]), 1e-15);
  }
}

TEST(Fine, TxCannotBeFittedAtTheHorizon) {
  std::mt19937_64 rng(test::kSeed + 40);
  Calibration truth;
  const auto s = one_term_campaign(MountTerm::TF, deg_to_rad(0.05), -2, 5, rng, truth);
  FineOptions o;
  o.terms = TermSelection::list;
  o.term_list[static_cast<int>(MountTerm::TX)] = true;
  EXPECT_THROW(fine_calibrate(s, o), ModelError);
  FineOptions a;
  a.terms = TermSelection::automatic;
  EXPECT_FALSE(fine_calibrate(s, a).terms_fitted[static_cast<int>(MountTerm::TX)]);
}

TEST(Fine, ParametersAreKeyedByBlockAndName) {
  std::mt19937_64 rng(test::kSeed + 41);
  Calibration truth;
  const auto s = one_term_campaign(MountTerm::IE, deg_to_rad(0.1), 0, 40, rng, truth);
  FineOptions o;
  o.terms = TermSelection::list;
  o.term_list[static_cast<int>(MountTerm::IE)] = true;
  const FineResult r = fine_calibrate(s, o);
  EXPECT_EQ(r.parameters.fitted_names(), (std::vector<std::string>{"rot_x", "rot_y", "rot_z", "IE"}));
  // The rotation block's covariance is the covariance of the rotation error:
  // the angle to the truth, squared, averages to its trace (χ² with 3 dof
  // over campaigns; here one campaign within a generous bound).
  const Eigen::Matrix3d C = r.rotation_covariance();
  const double err = rotation_angle_between(r.calibration.T_i_t, truth.T_i_t);
  EXPECT_LT(err * err, 16 * C.trace());
  EXPECT_NEAR(r.parameters.find("IE")->sigma, rad_to_deg(r.term_sigma_rad(MountTerm::IE)), 1e-15);
  EXPECT_EQ(r.parameters.index("IE"), 3);
  EXPECT_FALSE(r.parameters.index("CA").has_value());
  EXPECT_FALSE(r.parameters.find("CA")->fitted);
  EXPECT_TRUE(r.status.converged());
  EXPECT_GT(r.status.iterations, 0);
}

TEST(Fine, ATermLeftOutAsDegenerateIsWarned) {
  // CA near the horizon moves the LOS in azimuth by CA / cos E ≈ CA, as a
  // heading offset does: rot_z absorbs it (issue 31). The default must
  // say so, naming the pair and the elevations the pointing holds at.
  std::mt19937_64 rng(test::kSeed + 41);
  Calibration truth;
  const auto s = one_term_campaign(MountTerm::CA, deg_to_rad(0.03), -2, 5, rng, truth);
  FineOptions a;
  a.terms = TermSelection::automatic;
  const FineResult r = fine_calibrate(s, a);
  ASSERT_FALSE(r.terms_fitted[static_cast<int>(MountTerm::CA)]);
  bool said = false;
  for (const auto& w : r.warnings)
    if (w.rfind("CA (collimation) cannot be told apart from rot_z", 0) == 0 &&
        w.find("elevations (") != std::string::npos)
      said = true;
  EXPECT_TRUE(said) << (r.warnings.empty() ? std::string("no warning") : r.warnings.front());
  // Over a wide spread of elevations the terms separate: no such warning.
  Calibration wide;
  const auto t = one_term_campaign(MountTerm::CA, deg_to_rad(0.03), 5, 80, rng, wide);
  const FineResult rw = fine_calibrate(t, a);
  EXPECT_TRUE(rw.terms_fitted[static_cast<int>(MountTerm::CA)]);
  for (const auto& w : rw.warnings) EXPECT_EQ(w.find("cannot be told apart"), std::string::npos) << w;
}

TEST(Fine, AnAbsorbedTermWidensTheSigmaOfWhatAbsorbsIt) {
  // The campaign above: CA 0.03° near the horizon, which α (a turn about
  // the vertical) absorbs one for one (CA / cos E, cos E ≈ 1). α's σ must
  // carry what CA could be, the term tolerance (kTermToleranceDeg 1σ):
  // σ_α² ≈ σ_α,data² + tol². Taken as known to be zero, CA made α 0.03°
  // off at a σ ten times smaller.
  std::mt19937_64 rng(test::kSeed + 41);
  Calibration truth;
  const auto s = one_term_campaign(MountTerm::CA, deg_to_rad(0.03), -2, 5, rng, truth);
  FineOptions a;
  a.terms = TermSelection::automatic;
  const FineResult r = fine_calibrate(s, a);
  ASSERT_FALSE(r.terms_fitted[static_cast<int>(MountTerm::CA)]);
  const double tol = fine_detail::kTermToleranceDeg;
  const double sigma_alpha = rad_to_deg(std::sqrt(r.angles_covariance(0, 0)));  // rad² inside
  EXPECT_GT(sigma_alpha, 0.9 * tol);
  EXPECT_LT(sigma_alpha, 1.2 * tol);
  const double err_alpha = rad_to_deg(matrix_to_euler(r.calibration.T_i_t).alpha_rad -
                                      matrix_to_euler(truth.T_i_t).alpha_rad);
  EXPECT_LT(std::abs(err_alpha), 2 * sigma_alpha);
  // The same terms fixed by hand (nothing selected, nothing absorbed): the
  // classical σ, far smaller.
  FineOptions fixed;
  fixed.terms = TermSelection::list;
  fixed.term_list = r.terms_fitted;
  const FineResult plain = fine_calibrate(s, fixed);
  const double sigma_plain = rad_to_deg(std::sqrt(plain.angles_covariance(0, 0)));
  EXPECT_LT(sigma_plain, 0.2 * tol);
  EXPECT_NEAR(sigma_alpha * sigma_alpha, sigma_plain * sigma_plain + tol * tol, 0.15 * tol * tol);
  // Where the sightings are, α and CA compensate: the predicted pointing σ
  // stays of the data's order (the other terms left out add what the data
  // say they could be), far below the tolerance α now carries.
  EXPECT_LT(r.predicted_pointing_sigma_deg, 0.1 * tol);
  EXPECT_GE(r.predicted_pointing_sigma_deg, 0.999 * plain.predicted_pointing_sigma_deg);
}

TEST(Fine, TheSigmaOfATermLeftOutIsWhatTheDataAndItsToleranceSay) {
  // Elevations 5–80°, IE only in the truth: the other physical terms are
  // left out as insignificant. The σ allow for what they could be given
  // the data and the tolerance: about the σ of a fit with them free under
  // the tolerance prior (the second moment S + â âᵀ exceeds that fit's S
  // by â², of S's order), above the σ that takes them as zero.
  std::mt19937_64 rng(test::kSeed + 43);
  Calibration truth;
  const auto s = one_term_campaign(MountTerm::IE, deg_to_rad(0.03), 5, 80, rng, truth);
  FineOptions a;
  a.terms = TermSelection::automatic;
  const FineResult r = fine_calibrate(s, a);
  ASSERT_FALSE(r.terms_fitted[static_cast<int>(MountTerm::CA)]);
  FineOptions fixed;
  fixed.terms = TermSelection::list;
  fixed.term_list = r.terms_fitted;
  const FineResult plain = fine_calibrate(s, fixed);
  FineOptions free = fixed;
  for (int t = 0; t < kMountTermCount; ++t) {
    const MountTerm m = static_cast<MountTerm>(t);
    if (kMountTermTable[t].family != TermFamily::physical || r.terms_fitted[t] ||
        !fine_detail::term_supported(fine_detail::prepare(s, NoiseModel{}), m))
      continue;
    free.term_list[t] = true;
    free.term_prior_deg[t] = fine_detail::kTermToleranceDeg;
  }
  const FineResult wide = fine_calibrate(s, free);
  for (int k = 0; k < 3; ++k) {
    const double mine = std::sqrt(r.angles_covariance(k, k));
    const double base = std::sqrt(plain.angles_covariance(k, k));
    const double aug = std::sqrt(wide.angles_covariance(k, k));
    EXPECT_GE(mine, base) << k;
    EXPECT_GT(mine, 0.9 * aug) << k;
    EXPECT_LT(mine, 1.6 * aug) << k << ": " << mine << " vs " << aug << " base " << base;
  }
}

TEST(Fine, ThePredictedPointingSaysWhereItHolds) {
  // Sightings at encoder azimuths 350°…80° (across north) and elevations
  // 3°…40°: the domain is that arc, clockwise, and those elevations; around
  // the whole horizon it is every azimuth.
  std::mt19937_64 rng(test::kSeed + 44);
  const Calibration truth = random_truth(rng);
  const auto domain_of = [&](double az_lo, double az_span) {
    std::vector<TruePose> poses;
    for (int k = 0; k < 60; ++k)
      poses.push_back({{0, 0, 0}, {std::fmod(az_lo + az_span * k / 59.0 + 360.0, 360.0),
                                   3.0 + 37.0 * ((k * 7) % 60) / 59.0}});
    const auto s = simulate(truth, poses, NoiseModel{}, rng);
    double lo = 90, hi = -90;
    for (const Sighting& x : s) lo = std::min(lo, x.encoder->el_deg), hi = std::max(hi, x.encoder->el_deg);
    // Across north: the arc starts at the lowest encoder azimuth west of
    // north and ends at the highest east of it.
    double from = 360, to = 0;
    for (const Sighting& x : s) {
      const double az = std::fmod(x.encoder->az_deg + 360.0, 360.0);
      if (az >= 180) from = std::min(from, az);
      else to = std::max(to, az);
    }
    const FineResult r = fine_calibrate(s, FineOptions{});
    EXPECT_DOUBLE_EQ(r.pointing_elevations_deg[0], lo);
    EXPECT_DOUBLE_EQ(r.pointing_elevations_deg[1], hi);
    return std::array<double, 4>{r.pointing_azimuths_deg[0], r.pointing_azimuths_deg[1], from, to};
  };
  const auto arc = domain_of(350.0, 90.0);
  EXPECT_NEAR(arc[0], arc[2], 1e-9);
  EXPECT_NEAR(arc[1], arc[3], 1e-9);
  const auto all = domain_of(0.0, 354.0);
  EXPECT_EQ(all[0], 0.0);
  EXPECT_EQ(all[1], 360.0);
}
