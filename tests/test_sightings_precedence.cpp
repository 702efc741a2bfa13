// The sightings CSV (SPEC section 3): which target a row names when it has
// both groups, and the position-derived target against GeographicLib's own
// local Cartesian conversion.
#include <gtest/gtest.h>

#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>
#include <sstream>

#include "tcal/angle.hpp"
#include "tcal/sightings.hpp"

using namespace tcal;

namespace {
// Vehicle and a target ~10 km away at azimuth ≈ 239.7° (the paper's site).
constexpr const char* kHeader =
    "id,ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg,"
    "target_az_deg,target_el_deg,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,"
    "target_lat_deg,target_lon_deg,target_h_m\n";

AzElDeg geographiclib_azel(double lat0, double lon0, double h0, double lat, double lon,
                           double h, double* range = nullptr) {
  const GeographicLib::LocalCartesian lc(lat0, lon0, h0);
  double x = 0, y = 0, z = 0;
  lc.Forward(lat, lon, h, x, y, z);
  if (range) *range = std::sqrt(x * x + y * y + z * z);
  double az = rad_to_deg(std::atan2(x, y));
  if (az < 0) az += 360;
  return {az, rad_to_deg(std::atan2(z, std::hypot(x, y)))};
}
}  // namespace

TEST(SightingsPrecedence, AngleColumnsWinOverPositions) {
  // Row 1 has both groups, far apart (angles 100°/3°, positions ≈ 239.7°/−0.2°):
  // the angles are the target (sightings.hpp, SPEC section 3); the positions
  // are kept and give the range. Row 2 leaves the angles empty: positions.
  std::istringstream in(std::string(kHeader) +
                        "a,10,0,0,5,1,100.0,3.0,43.88,125.35,220,43.835,125.27,200\n"
                        "b,10,0,0,5,1,,,43.88,125.35,220,43.835,125.27,200\n");
  const auto s = read_sightings(in, "both.csv", {true, true, 0.0});
  ASSERT_EQ(s.size(), 2u);
  ASSERT_TRUE(s[0].target_n && s[1].target_n);
  EXPECT_DOUBLE_EQ(s[0].target_n->az_deg, 100.0);
  EXPECT_DOUBLE_EQ(s[0].target_n->el_deg, 3.0);
  ASSERT_TRUE(s[0].vehicle_position && s[0].target_position && s[0].range_m);

  double range = 0;
  const AzElDeg ref = geographiclib_azel(43.88, 125.35, 220, 43.835, 125.27, 200, &range);
  EXPECT_NEAR(*s[0].range_m, range, 1e-6);
  EXPECT_NEAR(azimuth_difference_deg(s[1].target_n->az_deg, ref.az_deg), 0.0, 1e-9);
  EXPECT_NEAR(s[1].target_n->el_deg, ref.el_deg, 1e-9);
  ASSERT_TRUE(s[1].range_m);
  EXPECT_NEAR(*s[1].range_m, range, 1e-6);
  // The two targets do differ: the test above would notice the wrong one.
  EXPECT_GT(std::abs(azimuth_difference_deg(ref.az_deg, 100.0)), 100.0);
}

TEST(SightingsPrecedence, RefractionRaisesPositionTargetsOnly) {
  std::istringstream a(std::string(kHeader) +
                       "a,10,0,0,5,1,100.0,3.0,43.88,125.35,220,43.835,125.27,200\n"
                       "b,10,0,0,5,1,,,43.88,125.35,220,43.835,125.27,200\n");
  std::istringstream b(a.str());
  const auto geo = read_sightings(a, "x.csv", {true, true, 0.0});
  const auto ref = read_sightings(b, "x.csv", {true, true, 0.13});
  // Angles given: untouched by k.
  EXPECT_DOUBLE_EQ(ref[0].target_n->el_deg, 3.0);
  // Positions: raised by k θ / 2, θ = range / R (R within 0.3 % of 6.38e6 m).
  const double lift = rad_to_deg(0.13 * (*geo[1].range_m / 6.38e6) / 2);
  EXPECT_NEAR(ref[1].target_n->el_deg - geo[1].target_n->el_deg, lift, 0.01 * lift);
}
