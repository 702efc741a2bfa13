#include <gtest/gtest.h>

#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/direction.hpp"
#include "tcal/error.hpp"
#include "test_support.hpp"

using namespace tcal;

TEST(Direction, Eq4CardinalDirections) {
  EXPECT_LT((direction_from_azel({0, 0}) - Eigen::Vector3d(0, 1, 0)).norm(), 1e-15);
  EXPECT_LT((direction_from_azel({90, 0}) - Eigen::Vector3d(1, 0, 0)).norm(), 1e-15);
  EXPECT_LT((direction_from_azel({0, 90}) - Eigen::Vector3d(0, 0, 1)).norm(), 1e-15);
}

TEST(Direction, AzElRoundTrip) {
  std::mt19937_64 rng(test::kSeed + 3);
  for (int k = 0; k < 5000; ++k) {
    const AzElDeg a{test::uniform(rng, 0, 360), test::uniform(rng, -89.999, 89.999)};
    const AzElDeg b = azel_from_direction(3.7 * direction_from_azel(a));
    EXPECT_NEAR(azimuth_difference_deg(b.az_deg, a.az_deg), 0.0, 1e-9);
    EXPECT_NEAR(b.el_deg, a.el_deg, 1e-12);
    EXPECT_GE(b.az_deg, 0.0);
    EXPECT_LT(b.az_deg, 360.0);
  }
}

TEST(Direction, AzimuthWrapsNearNorth) {
  EXPECT_NEAR(azel_from_direction(direction_from_azel({359.9999999, 0})).az_deg, 359.9999999,
              1e-9);
  const AzElDeg n = azel_from_direction(Eigen::Vector3d(-0.0, 1.0, 0.0));
  EXPECT_EQ(n.az_deg, 0.0);
  EXPECT_FALSE(std::signbit(n.az_deg));
  EXPECT_EQ(azel_from_direction(Eigen::Vector3d(-1e-300, 1.0, 0.0)).az_deg, 0.0);
}

TEST(Direction, ZenithAndNadirHaveDefinedAzimuth) {
  const AzElDeg z = azel_from_direction(Eigen::Vector3d(0, 0, 2));
  EXPECT_EQ(z.el_deg, 90.0);
  EXPECT_EQ(z.az_deg, 0.0);
  const AzElDeg d = azel_from_direction(Eigen::Vector3d(0, 0, -1), 123.0);
  EXPECT_EQ(d.el_deg, -90.0);
  EXPECT_EQ(d.az_deg, 123.0);
  EXPECT_EQ(azel_from_direction(Eigen::Vector3d(0, 0, 1), 360.0).az_deg, 0.0);
}

TEST(Direction, ElevationAccurateNearZenith) {
  const AzElDeg a{33.0, 90.0 - 1e-7};
  EXPECT_NEAR(azel_from_direction(direction_from_azel(a)).el_deg, a.el_deg, 1e-12);
}

TEST(Direction, ZeroVectorThrows) {
  EXPECT_THROW(azel_from_direction(Eigen::Vector3d::Zero()), ModelError);
  EXPECT_THROW(azel_from_direction(Eigen::Vector3d(NAN, 0, 1)), ModelError);
}

TEST(Direction, AngleBetweenSmallAngles) {
  const Eigen::Vector3d a = direction_from_azel({10, 5});
  const Eigen::Vector3d b = direction_from_azel({10, 5 + 1e-8});
  EXPECT_NEAR(angle_between_deg(a, b), 1e-8, 1e-15);
}
