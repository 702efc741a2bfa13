#include <gtest/gtest.h>

#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/pointing.hpp"
#include "test_support.hpp"

using namespace tcal;

namespace {
void expect_same_direction(const AzElDeg& a, const AzElDeg& b, double tol_deg) {
  EXPECT_NEAR(a.el_deg, b.el_deg, tol_deg);
  // Azimuth is compared as an arc on the sky: at the zenith it has no meaning.
  EXPECT_NEAR(azimuth_difference_deg(a.az_deg, b.az_deg) * std::cos(deg_to_rad(b.el_deg)), 0.0,
              tol_deg);
  EXPECT_LT(angle_between_deg(direction_from_azel(a), direction_from_azel(b)), tol_deg);
}
}  // namespace

TEST(Pointing, DisplayOfGuideIsIdentity) {
  std::mt19937_64 rng(test::kSeed + 5);
  for (int k = 0; k < 5000; ++k) {
    Calibration cal;
    cal.T_i_t = euler_to_matrix(test::random_euler(rng, 5.0));
    const Attitude att = test::random_attitude(rng, 15.0);
    AzElDeg target{test::uniform(rng, 0, 360), test::uniform(rng, -89.999, 89.999)};
    if (k % 4 == 0) target.az_deg = wrap_0_360_deg(test::uniform(rng, -1e-6, 1e-6));
    if (k % 4 == 1) target.el_deg = (k % 8 == 1 ? 1 : -1) * test::uniform(rng, 89.99, 89.99999);
    const AzElDeg back = display(cal, att, guide(cal, att, target));
    expect_same_direction(back, target, 1e-9);
  }
}

TEST(Pointing, DisplayOfGuideIsIdentityWithMountTerms) {
  std::mt19937_64 rng(test::kSeed + 6);
  for (int k = 0; k < 3000; ++k) {
    Calibration cal;
    cal.T_i_t = euler_to_matrix(test::random_euler(rng, 5.0));
    cal.mount = test::random_mount(rng, 0.1);
    const Attitude att = test::random_attitude(rng, 10.0);
    const AzElDeg target{test::uniform(rng, 0, 360), test::uniform(rng, -60, 70)};
    expect_same_direction(display(cal, att, guide(cal, att, target)), target, 1e-9);
  }
}

TEST(Pointing, GuideIsTheAzElOfTheChainedTransform) {
  Calibration cal;
  cal.T_i_t = euler_to_matrix({0.02, -0.01, 0.005});
  const Attitude att{89.55, 0.10, -0.10};
  const AzElDeg target{1.01, 0.50};
  const Eigen::Vector3d v_t =
      cal.T_i_t * T_n_i_from_attitude(att) * direction_from_azel(target);
  const AzElDeg expected = azel_from_direction(v_t);
  const AzElDeg cmd = guide(cal, att, target);
  EXPECT_NEAR(cmd.az_deg, expected.az_deg, 1e-12);
  EXPECT_NEAR(cmd.el_deg, expected.el_deg, 1e-12);
}

TEST(Pointing, IdentityCalibrationAtZeroAttitudePassesThrough) {
  const Calibration cal;
  const AzElDeg t{239.712, -0.118};
  const AzElDeg c = guide(cal, {}, t);
  EXPECT_NEAR(c.az_deg, t.az_deg, 1e-12);
  EXPECT_NEAR(c.el_deg, t.el_deg, 1e-12);
  // Heading H turns the vehicle clockwise: a target then sits at A − H.
  const AzElDeg c2 = guide(cal, {30.0, 0, 0}, t);
  EXPECT_NEAR(c2.az_deg, t.az_deg - 30.0, 1e-12);
}

TEST(Pointing, CoarseModelUsesAttitudePlusOffsets) {
  Calibration cal;
  cal.kind = CalibrationKind::coarse;
  cal.delta_pitch_deg = 0.186;
  cal.delta_roll_deg = -0.051;
  const Attitude att{100.0, 1.0, -2.0};
  const Eigen::Matrix3d expected = T_n_i_from_attitude({100.0, 1.186, -2.051});
  EXPECT_LT((cal.T_n_t(att) - expected).cwiseAbs().maxCoeff(), 1e-15);
}

TEST(Pointing, ErrorAcrossNorthIsSmall) {
  const PointingError e = pointing_error({0.01, 0.5}, {359.99, 0.5});
  EXPECT_NEAR(e.az_deg, 0.02, 1e-12);
  EXPECT_NEAR(e.total_deg, 0.02 * std::cos(deg_to_rad(0.5)), 1e-8);
}

TEST(Pointing, ErrorIsDisplayedMinusTrue) {
  // Independent reference: the signed differences, azimuth wrapped to
  // (−180, 180], and the great-circle angle by the haversine formula.
  auto haversine_deg = [](const AzElDeg& a, const AzElDeg& b) {
    const double e1 = deg_to_rad(a.el_deg), e2 = deg_to_rad(b.el_deg);
    const double dA = deg_to_rad(a.az_deg - b.az_deg), dE = e1 - e2;
    const double h = std::pow(std::sin(dE / 2), 2) +
                     std::cos(e1) * std::cos(e2) * std::pow(std::sin(dA / 2), 2);
    return rad_to_deg(2 * std::asin(std::sqrt(h)));
  };
  struct Case {
    AzElDeg shown, truth;
    double daz, del;
  };
  const Case cases[] = {
      {{10.5, 2.0}, {10.0, 2.25}, 0.5, -0.25},
      {{200.0, -1.0}, {200.3, -1.4}, -0.3, 0.4},
      {{359.9, 0.0}, {0.1, 0.0}, -0.2, 0.0},
      {{0.1, 0.3}, {359.9, 0.1}, 0.2, 0.2},
      {{90.0, 45.0}, {270.0, 45.0}, 180.0, 0.0},  // (−180, 180]: +180, not −180
      {{179.0, 10.0}, {181.0, 10.5}, -2.0, -0.5},
  };
  for (const Case& c : cases) {
    const PointingError e = pointing_error(c.shown, c.truth);
    EXPECT_NEAR(e.az_deg, c.daz, 1e-12) << c.shown.az_deg << " vs " << c.truth.az_deg;
    EXPECT_NEAR(e.el_deg, c.del, 1e-12);
    EXPECT_NEAR(e.total_deg, haversine_deg(c.shown, c.truth), 1e-9);
  }
}

TEST(Pointing, DisplayErrorOfAKnownMisreading) {
  // T_i_t = T_z(α): the turntable frame turned by α about the vertical, so a
  // target at azimuth A reads A + α on the encoder (as heading H makes it
  // A − H, eq. 7). An encoder reading δA, δE too far gives a display error
  // of +δA, +δE (displayed minus true), at any vehicle heading.
  const double alpha = 0.3, dA = 0.05, dE = -0.02;
  Calibration cal;
  cal.T_i_t = euler_to_matrix({deg_to_rad(alpha), 0, 0});
  for (double H : {0.0, 37.0, 290.0}) {
    const AzElDeg target{123.4, 1.5};
    const AzElDeg enc{wrap_0_360_deg(target.az_deg - H + alpha + dA), target.el_deg + dE};
    const AzElDeg shown = display(cal, {H, 0, 0}, enc);
    EXPECT_NEAR(shown.az_deg, target.az_deg + dA, 1e-9);
    EXPECT_NEAR(shown.el_deg, target.el_deg + dE, 1e-9);
    const PointingError e = pointing_error(shown, target);
    EXPECT_NEAR(e.az_deg, dA, 1e-9);
    EXPECT_NEAR(e.el_deg, dE, 1e-9);
  }
}
