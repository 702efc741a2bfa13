// NMEA 0183 sentences (nmea.hpp). Test lines follow the field lists of
// NMEA 0183 v4.11 (GGA, ZDA, HDT) and of the NovAtel OEM7 Commands and Logs
// Reference Manual (PASHR, GPGGA, GPZDA, GPHDT); checksums are computed
// here independently.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>

#include "tcal/nmea.hpp"
#include "tcal/utc_time.hpp"

namespace tcal::nmea {
namespace {

// "$" + body + "*hh": the XOR of the body's bytes, written independently of
// the parser with std::accumulate.
std::string framed(const std::string& body) {
  const unsigned x = std::accumulate(body.begin(), body.end(), 0u, [](unsigned a, char c) {
    return a ^ static_cast<unsigned char>(c);
  });
  char buf[8];
  std::snprintf(buf, sizeof buf, "*%02X", x);
  return "$" + body + buf;
}

TEST(Nmea, KnownPublishedChecksum) {
  // The GGA example of the NMEA literature (gpsd's "NMEA revealed", D.
  // DePriester's NMEA data page): checksum 47.
  const auto r =
      parse_sentence("$GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,*47");
  ASSERT_EQ(r.status, Status::ok) << r.problem;
  const auto& g = std::get<Gga>(*r.sentence);
  EXPECT_NEAR(g.time_of_day_s, 12 * 3600 + 35 * 60 + 19, 1e-12);
  EXPECT_NEAR(g.lat_deg, 48 + 7.038 / 60, 1e-12);
  EXPECT_NEAR(g.lon_deg, 11 + 31.0 / 60, 1e-12);
  EXPECT_NEAR(g.ellipsoidal_height_m(), 545.4 + 46.9, 1e-9);
  EXPECT_EQ(g.quality, 1);
}

TEST(Nmea, PashrFieldsAndSigns) {
  // NovAtel OEM7 PASHR field order; ArduPilot writes the same with signed
  // roll and pitch ("%c%.2f").
  const auto r = parse_sentence(
      framed("PASHR,123816.80,312.95,T,-3.51,+1.25,+0.00,0.066,0.066,0.273,2,1") + "\r\n");
  ASSERT_EQ(r.status, Status::ok) << r.problem;
  const auto& p = std::get<Pashr>(*r.sentence);
  EXPECT_NEAR(p.time_of_day_s, 12 * 3600 + 38 * 60 + 16.8, 1e-9);
  EXPECT_DOUBLE_EQ(p.heading_deg, 312.95);
  EXPECT_DOUBLE_EQ(p.roll_deg, -3.51);  // left side down
  EXPECT_DOUBLE_EQ(p.pitch_deg, 1.25);  // nose up
  EXPECT_DOUBLE_EQ(*p.heading_sigma_deg, 0.273);
  EXPECT_EQ(*p.gps_quality, 2);
  EXPECT_EQ(*p.ins_status, 1);
}

TEST(Nmea, ZdaHdtAndGngga) {
  auto z = parse_sentence(framed("GPZDA,201530.00,04,07,2002,00,00"));
  ASSERT_EQ(z.status, Status::ok) << z.problem;
  EXPECT_EQ(std::get<Zda>(*z.sentence).year, 2002);
  EXPECT_EQ(std::get<Zda>(*z.sentence).month, 7);
  EXPECT_EQ(std::get<Zda>(*z.sentence).day, 4);
  auto h = parse_sentence(framed("GPHDT,75.5664,T"));
  ASSERT_EQ(h.status, Status::ok);
  EXPECT_DOUBLE_EQ(std::get<Hdt>(*h.sentence).heading_deg, 75.5664);
  auto g = parse_sentence(
      framed("GNGGA,001043.00,3351.2343,S,15112.6890,W,4,12,0.8,36.2,M,22.1,M,1.0,0000"));
  ASSERT_EQ(g.status, Status::ok) << g.problem;
  EXPECT_NEAR(std::get<Gga>(*g.sentence).lat_deg, -(33 + 51.2343 / 60), 1e-12);
  EXPECT_NEAR(std::get<Gga>(*g.sentence).lon_deg, -(151 + 12.6890 / 60), 1e-12);
}

TEST(Nmea, CorruptLines) {
  const std::string good =
      framed("PASHR,123816.80,312.95,T,-3.51,+1.25,+0.00,0.066,0.066,0.273,2,1");
  std::string flipped = good;
  flipped[20] = flipped[20] == '1' ? '2' : '1';
  EXPECT_EQ(parse_sentence(flipped).problem, "bad checksum");
  EXPECT_EQ(parse_sentence(good.substr(0, good.size() - 3)).problem, "no checksum");
  EXPECT_EQ(parse_sentence(good.substr(0, 30)).status, Status::corrupt);  // truncated
  EXPECT_EQ(parse_sentence(framed("PASHR,123816.80,312.95,M,-3.51,+1.25")).status, Status::corrupt);
  EXPECT_EQ(parse_sentence(framed("PASHR,126016.80,312.95,T,-3.51,+1.25")).problem, "bad time");
  EXPECT_EQ(parse_sentence(framed("GPZDA,201530.00,30,02,2002,00,00")).problem, "bad date");
  EXPECT_EQ(
      parse_sentence(framed("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"))
          .status,
      Status::unsupported);
  EXPECT_EQ(parse_sentence("garbage").status, Status::corrupt);
}

std::int64_t midnight(int y, int m, int d) {
  return days_from_civil(y, m, d) * 86400 * kNsPerS;
}
std::int64_t ns(double s) {
  return std::llround(s * 1e9);
}

TEST(Nmea, DateRules) {
  // Lines at 23:59:59.5 and 00:00:00.5 before the first ZDA (00:00:01 on
  // 2026-01-01): the first is later in the day than the ZDA, so it is on
  // 2025-12-31; then the time of day falls by 24 h − 1 s at the next
  // midnight; and a later ZDA resets the date.
  std::vector<TimeOfDayStamp> s{
      {86399.5, {}}, {0.5, {}},    {1.0, Zda{1.0, 2026, 1, 1}},       {43200.0, {}}, {86399.9, {}},
      {0.1, {}},     {3600.0, {}}, {3601.0, Zda{3601.0, 2026, 1, 2}}, {3602.0, {}}};
  const auto t = assign_utc(s);
  ASSERT_TRUE(t);
  EXPECT_EQ((*t)[0], midnight(2025, 12, 31) + ns(86399.5));
  EXPECT_EQ((*t)[1], midnight(2026, 1, 1) + ns(0.5));
  EXPECT_EQ((*t)[2], midnight(2026, 1, 1) + ns(1.0));
  EXPECT_EQ((*t)[4], midnight(2026, 1, 1) + ns(86399.9));
  EXPECT_EQ((*t)[5], midnight(2026, 1, 2) + ns(0.1));
  EXPECT_EQ((*t)[6], midnight(2026, 1, 2) + ns(3600.0));
  EXPECT_EQ((*t)[8], midnight(2026, 1, 2) + ns(3602.0));
  // A small step back (out-of-order line, < 12 h) is not a midnight.
  const auto u = assign_utc({{10.0, Zda{10.0, 2026, 3, 1}}, {9.0, {}}});
  EXPECT_EQ((*u)[1], midnight(2026, 3, 1) + ns(9.0));
  EXPECT_FALSE(assign_utc({{1.0, {}}, {2.0, {}}}));
}

}  // namespace
}  // namespace tcal::nmea
