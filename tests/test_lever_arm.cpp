#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/lever_arm.hpp"
#include "test_support.hpp"

using namespace tcal;

namespace {
/// Columns: east, north, up of the geodetic point (lat, lon), in ECEF.
Eigen::Matrix3d enu_to_ecef(double lat_deg, double lon_deg) {
  const double f = deg_to_rad(lat_deg), l = deg_to_rad(lon_deg);
  Eigen::Matrix3d R;
  R << -std::sin(l), -std::sin(f) * std::cos(l), std::cos(f) * std::cos(l),  //
      std::cos(l), -std::sin(f) * std::sin(l), std::cos(f) * std::sin(l),    //
      0.0, std::cos(f), std::sin(f);
  return R;
}

/// T_n_i = T_y(R) T_x(P) T_z(−H) written out from SPEC section 1.
Eigen::Matrix3d T_n_i_spec(const Attitude& a) {
  const double h = -deg_to_rad(a.heading_deg), p = deg_to_rad(a.pitch_deg),
               r = deg_to_rad(a.roll_deg);
  Eigen::Matrix3d Tz, Tx, Ty;
  Tz << std::cos(h), std::sin(h), 0, -std::sin(h), std::cos(h), 0, 0, 0, 1;
  Tx << 1, 0, 0, 0, std::cos(p), std::sin(p), 0, -std::sin(p), std::cos(p);
  Ty << std::cos(r), 0, -std::sin(r), 0, 1, 0, std::sin(r), 0, std::cos(r);
  return Ty * Tx * Tz;
}
}  // namespace

TEST(LeverArm, AgreesWithAnEcefDerivationFrom200m) {
  // Second derivation: CartConvert's ECEF of both points, the centre as the
  // vehicle plus the arm rotated i → n → ECEF, the difference rotated to ENU
  // at the vehicle.
  std::mt19937_64 rng(test::kSeed + 52);
  for (int k = 0; k < 30; ++k) {
    const GeodeticPosition veh{test::uniform(rng, -75, 75), test::uniform(rng, -180, 180),
                               test::uniform(rng, -50, 2500)};
    const double range = test::uniform(rng, 200, 2000), dir = test::uniform(rng, 0, 2 * kPi);
    const double m_per_deg = 111320.0;
    const GeodeticPosition tgt{
        veh.lat_deg + range * std::cos(dir) / m_per_deg,
        veh.lon_deg + range * std::sin(dir) / (m_per_deg * std::cos(deg_to_rad(veh.lat_deg))),
        veh.h_m + test::uniform(rng, -50, 150)};
    const Attitude att = test::random_attitude(rng, 12.0);
    const Eigen::Vector3d lever(test::uniform(rng, -2, 2), test::uniform(rng, -2, 2),
                                test::uniform(rng, -1, 2.5));
    const Eigen::Matrix3d R = enu_to_ecef(veh.lat_deg, veh.lon_deg);
    const Eigen::Vector3d centre = test::cartconvert(veh) + R * T_n_i_spec(att).transpose() * lever;
    const Eigen::Vector3d d_enu = R.transpose() * (test::cartconvert(tgt) - centre);
    ASSERT_TRUE(d_enu.allFinite());
    const double az = wrap_0_360_deg(rad_to_deg(std::atan2(d_enu.x(), d_enu.y())));
    const double el = rad_to_deg(std::atan2(d_enu.z(), std::hypot(d_enu.x(), d_enu.y())));
    const TargetAngles t = target_angles_from_centre(veh, att, lever, tgt);
    EXPECT_NEAR(azimuth_difference_deg(t.az_deg, az), 0.0, 2e-8) << k;
    EXPECT_NEAR(t.el_deg, el, 2e-8) << k;
    EXPECT_NEAR(t.range_m, d_enu.norm(), 1e-6);
    // The arm matters: without it the direction is off by about |arm|/range.
    const TargetAngles plain = target_angles(veh, tgt);
    const double shift =
        angle_between_deg(direction_from_azel(plain.azel()), direction_from_azel(t.azel()));
    EXPECT_GT(shift, 0.02 * rad_to_deg(lever.norm() / range));
  }
}

TEST(LeverArm, ForwardArmSeenAtRightAngles) {
  // Heading north, level, the turntable 2 m forward (north) of the position
  // point; a target 1 km due east: seen from the centre it is
  // atan(2/1000) = 0.1146° south of east, and 2 m nearer when due north.
  const GeodeticPosition veh{30.0, 100.0, 50.0};
  const double dlon = 1000.0 / (111319.49 * std::cos(deg_to_rad(30.0)));
  const GeodeticPosition east{30.0, 100.0 + dlon * 1.0015, 50.0};
  const TargetAngles base = target_angles(veh, east);
  const TargetAngles t = target_angles_from_centre(veh, {0, 0, 0}, {0, 2, 0}, east);
  EXPECT_NEAR(t.az_deg - base.az_deg, rad_to_deg(std::atan2(2.0, base.range_m)), 2e-6);
  EXPECT_NEAR(t.el_deg, base.el_deg, 1e-5);
  // Heading east: the same arm now points east, towards the target.
  const TargetAngles e = target_angles_from_centre(veh, {90, 0, 0}, {0, 2, 0}, east);
  EXPECT_NEAR(e.range_m, base.range_m - 2.0, 1e-3);
  // (not exactly 0: the parallel of latitude bends off the east direction)
  EXPECT_NEAR(azimuth_difference_deg(e.az_deg, base.az_deg), 0.0, 2e-5);
  // An arm up (Z of i) with the vehicle rolled right side down by 10°: the
  // centre moves 2 sin 10° to the right of the vehicle, i.e. east when heading north.
  const TargetAngles r = target_angles_from_centre(veh, {0, 0, 10}, {0, 0, 2}, east);
  const double s10 = std::sin(deg_to_rad(10.0)), c10 = std::cos(deg_to_rad(10.0));
  EXPECT_NEAR(r.range_m, std::hypot(base.range_m - 2.0 * s10, 2.0 * c10), 2e-4);
}

TEST(LeverArm, BadArmsThrow) {
  const GeodeticPosition veh{30.0, 100.0, 50.0}, tgt{30.001, 100.0, 50.0};
  EXPECT_THROW(target_angles_from_centre(veh, {}, {NAN, 0, 0}, tgt), InputError);
  EXPECT_THROW(target_angles_from_centre(veh, {}, {2000, 0, 0}, tgt), InputError);
  // The target at the turntable centre.
  const GeodeticPosition up{30.0, 100.0, 52.0};
  EXPECT_THROW(target_angles_from_centre(veh, {}, {0, 0, 2}, up), InputError);
}
