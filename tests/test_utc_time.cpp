// UTC time stamps: ISO 8601, civil dates, GPS → UTC (utc_time.hpp).
#include <gtest/gtest.h>

#include <chrono>

#include "tcal/utc_time.hpp"

namespace tcal {
namespace {

using namespace std::chrono;

// Independent civil-date arithmetic: the C++20 <chrono> calendar.
double unix_of(year_month_day d, double seconds_of_day = 0) {
  return static_cast<double>(sys_days(d).time_since_epoch().count()) * 86400.0 + seconds_of_day;
}

TEST(UtcTime, DaysFromCivilMatchesChrono) {
  for (const auto d : {year{1970} / 1 / 1, year{1980} / 1 / 6, year{2000} / 2 / 29,
                       year{2016} / 12 / 31, year{2100} / 3 / 1, year{1969} / 12 / 31})
    EXPECT_EQ(days_from_civil(int(d.year()), int(unsigned(d.month())), int(unsigned(d.day()))),
              sys_days(d).time_since_epoch().count());
}

TEST(UtcTime, ParsesIso8601) {
  const double t0 = unix_of(year{2026} / 12 / 12, 21 * 3600 + 19 * 60 + 47.125);
  for (const char* s : {"2026-12-12T21:19:47.125Z", "2026-12-12 21:19:47.125",
                        "2026-12-12T21:19:47.125+00:00", "2026-12-12T21:19:47,125Z"}) {
    const auto t = parse_iso8601_utc(s);
    ASSERT_TRUE(t) << s;
    EXPECT_NEAR(*t, t0, 1e-6) << s;
  }
  for (const char* s :
       {"2026-12-12", "2026-13-12T00:00:00Z", "2026-02-30T00:00:00Z", "2026-12-12T24:00:00Z",
        "2026-12-12T21:19:47.Z", "2026-12-12T21:19:47+01:00", "x026-12-12T21:19:47Z", ""})
    EXPECT_FALSE(parse_iso8601_utc(s)) << s;
}

TEST(UtcTime, FormatRoundTripsAndCarries) {
  const double t = unix_of(year{2024} / 2 / 29, 86399.9999996);
  EXPECT_EQ(format_iso8601_utc(t, 6), "2024-03-01T00:00:00.000000Z");
  EXPECT_EQ(format_iso8601_utc(unix_of(year{2024} / 2 / 29, 3661.25), 3),
            "2024-02-29T01:01:01.250Z");
  for (double s : {0.0, 0.010, 12345.678901, 86399.5})
    EXPECT_NEAR(*parse_iso8601_utc(format_iso8601_utc(unix_of(year{2030} / 7 / 1, s), 6)),
                unix_of(year{2030} / 7 / 1, s), 1e-6);
}

// GPS − UTC from the IERS table: 13 s in 2004, 17 s in 2016, 18 s since
// 2017-01-01 (IERS Bulletin C 52 and later).
TEST(UtcTime, GpsToUtcLeapSeconds) {
  // GPS week 1264, 144088 s (the NovAtel INSPVA example): 2004-03-29
  // 16:01:28 GPS, 13 leap seconds then.
  EXPECT_NEAR(gps_to_unix_utc(1264, 144088.0), unix_of(year{2004} / 3 / 29, 16 * 3600 + 88 - 13),
              1e-9);
  // Week 1930 starts at 2017-01-01T00:00:00 GPS, 17 s before the 18th leap
  // second took effect in GPS time: 2016-12-31T23:59:43 UTC.
  EXPECT_NEAR(gps_to_unix_utc(1930, 0.0), unix_of(year{2016} / 12 / 31, 86400 - 17), 1e-9);
  EXPECT_NEAR(gps_to_unix_utc(1930, 18.0), unix_of(year{2017} / 1 / 1, 0), 1e-9);
  // 2026-12-12T12:00:00 UTC is 18 s behind GPS.
  const double t = unix_of(year{2026} / 12 / 12, 43200);
  const double gps_s = t + 18 - unix_of(year{1980} / 1 / 6);
  const int week = static_cast<int>(gps_s / 604800);
  EXPECT_NEAR(gps_to_unix_utc(week, gps_s - week * 604800.0), t, 1e-6);
  EXPECT_EQ(gps_minus_utc_s(unix_of(year{1980} / 1 / 6)), 0);
  EXPECT_EQ(gps_minus_utc_s(unix_of(year{1998} / 6 / 1)), 12);
}

}  // namespace
}  // namespace tcal
