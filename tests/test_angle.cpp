#include <gtest/gtest.h>

#include <cmath>

#include "tcal/angle.hpp"

using namespace tcal;

TEST(Angle, Wrap0To360ExactValues) {
  EXPECT_EQ(wrap_0_360_deg(0.0), 0.0);
  EXPECT_FALSE(std::signbit(wrap_0_360_deg(-0.0)));
  EXPECT_EQ(wrap_0_360_deg(360.0), 0.0);
  EXPECT_EQ(wrap_0_360_deg(-360.0), 0.0);
  EXPECT_FALSE(std::signbit(wrap_0_360_deg(-360.0)));
  EXPECT_EQ(wrap_0_360_deg(720.0), 0.0);
  EXPECT_EQ(wrap_0_360_deg(180.0), 180.0);
  EXPECT_EQ(wrap_0_360_deg(-180.0), 180.0);
  EXPECT_EQ(wrap_0_360_deg(-10.0), 350.0);
  EXPECT_EQ(wrap_0_360_deg(370.0), 10.0);
}

TEST(Angle, Wrap0To360NeverReturns360) {
  const double tiny = -1e-300;
  EXPECT_EQ(wrap_0_360_deg(tiny), 0.0);
  const double r = wrap_0_360_deg(-1e-14);
  EXPECT_GE(r, 0.0);
  EXPECT_LT(r, 360.0);
  EXPECT_LT(wrap_0_360_deg(std::nextafter(360.0, 0.0)), 360.0);
}

TEST(Angle, WrapPm180) {
  EXPECT_EQ(wrap_pm180_deg(180.0), 180.0);
  EXPECT_EQ(wrap_pm180_deg(-180.0), 180.0);
  EXPECT_EQ(wrap_pm180_deg(540.0), 180.0);
  EXPECT_FALSE(std::signbit(wrap_pm180_deg(-0.0)));
  EXPECT_EQ(wrap_pm180_deg(360.0), 0.0);
  EXPECT_EQ(wrap_pm180_deg(190.0), -170.0);
  EXPECT_EQ(wrap_pm180_deg(-190.0), 170.0);
  EXPECT_NEAR(wrap_pm180_deg(359.999), -0.001, 1e-12);
}

TEST(Angle, RadianWrapsAgreeWithDegreeWraps) {
  for (double d = -1000.0; d <= 1000.0; d += 7.3) {
    EXPECT_NEAR(rad_to_deg(wrap_0_2pi_rad(deg_to_rad(d))), wrap_0_360_deg(d), 1e-9);
    EXPECT_NEAR(rad_to_deg(wrap_pm_pi_rad(deg_to_rad(d))), wrap_pm180_deg(d), 1e-9);
  }
}

TEST(Angle, AzimuthDifferenceAcrossNorth) {
  EXPECT_NEAR(azimuth_difference_deg(0.5, 359.5), 1.0, 1e-12);
  EXPECT_NEAR(azimuth_difference_deg(359.5, 0.5), -1.0, 1e-12);
}

TEST(Angle, DegRadConversions) {
  EXPECT_DOUBLE_EQ(deg_to_rad(180.0), kPi);
  EXPECT_DOUBLE_EQ(rad_to_deg(kPi / 2), 90.0);
  EXPECT_NEAR(kArcsecDeg * 3600.0, 1.0, 1e-15);
}
