// Sightings CSV: the rate columns and attitude_at (sightings.hpp, SPEC 5.1).
#include <gtest/gtest.h>

#include <sstream>

#include "tcal/error.hpp"
#include "tcal/sightings.hpp"

namespace tcal {
namespace {

TEST(Sightings, RatesAndLatency) {
  std::istringstream in(
      "ins_heading_deg,ins_pitch_deg,ins_roll_deg,ins_heading_rate_deg_s,ins_pitch_rate_deg_s,"
      "ins_roll_rate_deg_s\n10,1,2,10,-0.5,0.25\n10,1,2,,,\n");
  const auto s = read_sightings(in, "s.csv", {});
  ASSERT_EQ(s.size(), 2u);
  ASSERT_TRUE(s[0].ins_rate_deg_s);
  EXPECT_FALSE(s[1].ins_rate_deg_s);
  const Attitude a = attitude_at(s[0], 0.02);
  EXPECT_DOUBLE_EQ(a.heading_deg, 10.2);
  EXPECT_DOUBLE_EQ(a.pitch_deg, 0.99);
  EXPECT_DOUBLE_EQ(a.roll_deg, 2.005);
  EXPECT_DOUBLE_EQ(attitude_at(s[1], 0.02).heading_deg, 10.0);
  std::istringstream two(
      "ins_heading_deg,ins_pitch_deg,ins_roll_deg,ins_heading_rate_deg_s,"
      "ins_pitch_rate_deg_s\n1,2,3,4,5\n");
  EXPECT_THROW((void)read_sightings(two, "t.csv", {}), InputError);
  std::istringstream half(
      "ins_heading_deg,ins_pitch_deg,ins_roll_deg,ins_heading_rate_deg_s,"
      "ins_pitch_rate_deg_s,ins_roll_rate_deg_s\n1,2,3,4,,6\n");
  EXPECT_THROW((void)read_sightings(half, "h.csv", {}), InputError);
}

}  // namespace
}  // namespace tcal
