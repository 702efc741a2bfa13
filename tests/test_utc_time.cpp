// UTC time stamps: ISO 8601, civil dates, GPS → UTC (utc_time.hpp).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>

#include "tcal/utc_time.hpp"

namespace tcal {
namespace {

using namespace std::chrono;

// Independent civil-date arithmetic: the C++20 <chrono> calendar.
std::int64_t unix_of(year_month_day d, double seconds_of_day = 0) {
  return static_cast<std::int64_t>(sys_days(d).time_since_epoch().count()) * 86400 * kNsPerS +
         std::llround(seconds_of_day * 1e9);
}

TEST(UtcTime, DaysFromCivilMatchesChrono) {
  for (const auto d : {year{1970} / 1 / 1, year{1980} / 1 / 6, year{2000} / 2 / 29,
                       year{2016} / 12 / 31, year{2100} / 3 / 1, year{1969} / 12 / 31})
    EXPECT_EQ(days_from_civil(int(d.year()), int(unsigned(d.month())), int(unsigned(d.day()))),
              sys_days(d).time_since_epoch().count());
}

TEST(UtcTime, ParsesIso8601) {
  const std::int64_t t0 = unix_of(year{2026} / 12 / 12, 21 * 3600 + 19 * 60 + 47.125);
  for (const char* s : {"2026-12-12T21:19:47.125Z", "2026-12-12 21:19:47.125",
                        "2026-12-12T21:19:47.125+00:00", "2026-12-12T21:19:47,125Z"}) {
    const auto t = parse_iso8601_utc(s);
    ASSERT_TRUE(t) << s;
    EXPECT_EQ(*t, t0) << s;
  }
  for (const char* s :
       {"2026-12-12", "2026-13-12T00:00:00Z", "2026-02-30T00:00:00Z", "2026-12-12T24:00:00Z",
        "2026-12-12T21:19:47.Z", "2026-12-12T21:19:47+01:00", "x026-12-12T21:19:47Z", ""})
    EXPECT_FALSE(parse_iso8601_utc(s)) << s;
}

TEST(UtcTime, FormatRoundTripsAndCarries) {
  const std::int64_t t = unix_of(year{2024} / 2 / 29, 86399.9999996);
  EXPECT_EQ(format_iso8601_utc(t, 6), "2024-03-01T00:00:00.000000Z");
  EXPECT_EQ(format_iso8601_utc(unix_of(year{2024} / 2 / 29, 3661.25), 3),
            "2024-02-29T01:01:01.250Z");
  for (double s : {0.0, 0.010, 12345.678901, 86399.5})
    EXPECT_EQ(*parse_iso8601_utc(format_iso8601_utc(unix_of(year{2030} / 7 / 1, s), 6)),
              unix_of(year{2030} / 7 / 1, s));
  // Nanoseconds are exact: no rounding of a double near 1.8e9 s.
  EXPECT_EQ(*parse_iso8601_utc("2027-01-01T00:00:00.025Z") % kNsPerS, 25'000'000);
  EXPECT_EQ(*parse_iso8601_utc("2027-01-01T00:00:00.1234567896Z") % kNsPerS, 123'456'790);
  EXPECT_EQ(format_iso8601_utc(*parse_iso8601_utc("1969-12-31T23:59:59.25Z"), 2),
            "1969-12-31T23:59:59.25Z");
}

// GPS − UTC from the IERS table: 13 s in 2004, 17 s in 2016, 18 s since
// 2017-01-01 (IERS Bulletin C 52 and later).
TEST(UtcTime, GpsToUtcLeapSeconds) {
  // GPS week 1264, 144088 s (the NovAtel INSPVA example): 2004-03-29
  // 16:01:28 GPS, 13 leap seconds then.
  EXPECT_EQ(gps_to_unix_utc_ns(1264, 144088.0), unix_of(year{2004} / 3 / 29, 16 * 3600 + 88 - 13));
  // Week 1930 starts at 2017-01-01T00:00:00 GPS, 17 s before the 18th leap
  // second took effect in GPS time: 2016-12-31T23:59:43 UTC.
  EXPECT_EQ(gps_to_unix_utc_ns(1930, 0.0), unix_of(year{2016} / 12 / 31, 86400 - 17));
  EXPECT_EQ(gps_to_unix_utc_ns(1930, 18.0), unix_of(year{2017} / 1 / 1, 0));
  // 2026-12-12T12:00:00 UTC is 18 s behind GPS.
  const std::int64_t t = unix_of(year{2026} / 12 / 12, 43200);
  const double gps_s = ns_to_s(t - unix_of(year{1980} / 1 / 6)) + 18;
  const int week = static_cast<int>(gps_s / 604800);
  EXPECT_EQ(gps_to_unix_utc_ns(week, gps_s - week * 604800.0), t);
  EXPECT_EQ(gps_minus_utc_s(unix_of(year{1980} / 1 / 6)), 0);
  EXPECT_EQ(gps_minus_utc_s(unix_of(year{1998} / 6 / 1)), 12);
}

}  // namespace
}  // namespace tcal
