#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/geodesy.hpp"
#include "test_support.hpp"

using namespace tcal;

namespace {
}  // namespace

TEST(Geodesy, AgreesWithCartConvert) {
  std::mt19937_64 rng(test::kSeed + 7);
  for (int k = 0; k < 40; ++k) {
    const GeodeticPosition veh{test::uniform(rng, -80, 80), test::uniform(rng, -180, 180),
                               test::uniform(rng, -100, 3000)};
    const double dist_deg = test::uniform(rng, 0.01, 0.5);
    const double dir = test::uniform(rng, 0, 2 * kPi);
    const GeodeticPosition tgt{veh.lat_deg + dist_deg * std::cos(dir),
                               veh.lon_deg + dist_deg * std::sin(dir),
                               test::uniform(rng, -100, 5000)};
    const Eigen::Vector3d enu = test::cartconvert(tgt, &veh);
    ASSERT_TRUE(enu.allFinite());
    const TargetAngles t = target_angles(veh, tgt);
    const double az = wrap_0_360_deg(rad_to_deg(std::atan2(enu.x(), enu.y())));
    const double el = rad_to_deg(std::atan2(enu.z(), std::hypot(enu.x(), enu.y())));
    EXPECT_NEAR(azimuth_difference_deg(t.az_deg, az), 0.0, 1e-8);
    EXPECT_NEAR(t.el_deg, el, 1e-8);
    EXPECT_NEAR(t.range_m, enu.norm(), 1e-6);
  }
}

TEST(Geodesy, CurvatureDropAt10km) {
  // Equal ellipsoidal heights, 10 km north: the target sits θ/2 below the
  // horizontal, θ = s/M the geocentric angle on the meridian circle.
  const double lat = 43.8;
  const double a = 6378137.0, f = 1 / 298.257223563, e2 = f * (2 - f);
  const double s = std::sin(deg_to_rad(lat));
  const double M = a * (1 - e2) / std::pow(1 - e2 * s * s, 1.5);
  const double dlat = rad_to_deg(10000.0 / M);
  const TargetAngles t = target_angles({lat, 125.3, 200.0}, {lat + dlat, 125.3, 200.0});
  EXPECT_NEAR(azimuth_difference_deg(t.az_deg, 0.0), 0.0, 1e-9);
  EXPECT_NEAR(t.el_deg, -rad_to_deg(10000.0 / M) / 2, 2e-6);
  EXPECT_NEAR(t.el_deg, -0.045, 0.0006);
  EXPECT_NEAR(t.range_m, 10000.0, 0.5);
}

TEST(Geodesy, RefractionRaisesElevationByKThetaOverTwo) {
  const GeodeticPosition v{30.0, 100.0, 50.0}, tg{30.0, 100.1, 50.0};
  const TargetAngles geo = target_angles(v, tg);
  const TargetAngles ref = target_angles(v, tg, 0.13);
  const double theta = geo.range_m / 6.38e6;  // within 0.3 % of the true radius
  EXPECT_NEAR(ref.el_deg - geo.el_deg, rad_to_deg(0.13 * theta / 2), 0.01 * rad_to_deg(0.13 * theta / 2));
  EXPECT_DOUBLE_EQ(ref.az_deg, geo.az_deg);
}

TEST(Geodesy, BadPositionsThrow) {
  EXPECT_THROW(target_angles({91, 0, 0}, {0, 0, 0}), InputError);
  EXPECT_THROW(target_angles({0, 0, 0}, {0, 0, NAN}), InputError);
  EXPECT_THROW(target_angles({10, 10, 5}, {10, 10, 5}), InputError);
}
