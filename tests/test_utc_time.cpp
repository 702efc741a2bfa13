// UTC time stamps: ISO 8601, civil dates, GPS → UTC (utc_time.hpp).
#include <erfa.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <optional>

#include "tcal/celestial.hpp"
#include "tcal/error.hpp"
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

// The civil calendar (ERFA's eraCal2jd/eraJd2cal) against <chrono>, every
// day of the years the time scale takes.
TEST(UtcTime, CivilCalendarMatchesChronoEveryDay) {
  EXPECT_EQ(days_from_civil(2026, 2, 30), days_from_civil(2026, 3, 2));  // counts on, as documented
  for (sys_days d = sys_days(year{1970} / 1 / 1); d <= sys_days(year{2261} / 12 / 31);
       d += days{1}) {
    const year_month_day ymd(d);
    const int y = int(ymd.year()), m = int(unsigned(ymd.month())), dd = int(unsigned(ymd.day()));
    const std::int64_t n = d.time_since_epoch().count();
    ASSERT_EQ(days_from_civil(y, m, dd), n) << y << "-" << m << "-" << dd;
    int y2 = 0, m2 = 0, d2 = 0;
    civil_from_days(n, y2, m2, d2);
    ASSERT_EQ(y2 * 10000 + m2 * 100 + d2, y * 10000 + m * 100 + dd) << n;
    if (dd == 1) {
      ASSERT_EQ(days_in_month(y, m), int(unsigned((ymd.year() / ymd.month() / last).day())))
          << y << "-" << m;
    }
  }
}

// TAI − UTC from ERFA, against IERS Bulletin C: the known values, the 27
// leap seconds of 1972..2016 at the ends of their days, none since.
TEST(UtcTime, TaiMinusUtcKnownValues) {
  EXPECT_EQ(tai_minus_utc_s(2017, 1, 1), 37);
  EXPECT_EQ(tai_minus_utc_s(2016, 12, 31), 36);
  EXPECT_EQ(tai_minus_utc_s(1972, 1, 1), 10);
  EXPECT_EQ(tai_minus_utc_s(1971, 12, 31), 10);  // tcal's convention before 1972
  EXPECT_EQ(tai_minus_utc_s(1970, 1, 1), 10);
  EXPECT_EQ(tai_minus_utc_s(1972, 6, 30), 10);
  EXPECT_EQ(tai_minus_utc_s(1972, 7, 1), 11);
  EXPECT_EQ(tai_minus_utc_s(1999, 1, 1), 32);
  EXPECT_EQ(tai_minus_utc_s(2008, 12, 31), 33);
  EXPECT_EQ(tai_minus_utc_s(2012, 7, 1), 35);
  EXPECT_EQ(tai_minus_utc_s(2015, 7, 1), 36);
  EXPECT_EQ(tai_minus_utc_s(2026, 12, 22), 37);
  EXPECT_EQ(tai_minus_utc_s(2261, 12, 31), 37);  // beyond the table: its last value
  int leaps = 0;
  for (sys_days d = sys_days(year{1970} / 1 / 1); d <= sys_days(year{2261} / 12 / 31);
       d += days{1}) {
    const year_month_day ymd(d);
    const int y = int(ymd.year()), m = int(unsigned(ymd.month())), dd = int(unsigned(ymd.day()));
    const int len = utc_day_length_s(y, m, dd);
    if (len == 86400) continue;
    ++leaps;
    ASSERT_EQ(len, 86401) << y << "-" << m << "-" << dd;
    EXPECT_TRUE((m == 6 && dd == 30) || (m == 12 && dd == 31)) << y << "-" << m << "-" << dd;
    // The leap second's own instants, formatted as second 60, and the next
    // day's midnight one second after 23:59:60.
    const std::int64_t t = *utc_ns_from_civil(y, m, dd, 86400'250'000'000LL);
    char want[40];
    std::snprintf(want, sizeof want, "%04d-%02d-%02dT23:59:60.250Z", y, m, dd);
    EXPECT_EQ(format_iso8601_utc(t, 3), want);
    const year_month_day next(d + days{1});
    EXPECT_EQ(*utc_ns_from_civil(int(next.year()), int(unsigned(next.month())),
                                 int(unsigned(next.day())), 0) -
                  t,
              750'000'000LL);
  }
  EXPECT_EQ(leaps, 27);
}

// The one grammar (utc_time.hpp): each accepted form, the same instant.
TEST(UtcTime, OneGrammarAcceptedForms) {
  const std::int64_t t0 = unix_of(year{2026} / 12 / 12, 21 * 3600 + 19 * 60 + 47.125);
  for (const char* s :
       {"2026-12-12T21:19:47.125Z", "2026-12-12t21:19:47.125z", "2026-12-12 21:19:47.125",
        "2026-12-12T21:19:47,125Z", "2026-12-12T21:19:47.125+00:00", "2026-12-12T21:19:47.125+0000",
        "2026-12-12T21:19:47.125+00", "2026-12-12T21:19:47.125-00:00",
        "2026-12-12T21:19:47.125-0000", "2026-12-12T21:19:47.125-00",
        " \t2026-12-12T21:19:47.125Z ", "2026-12-12T21:19:47.1250000000Z"}) {
    const auto t = parse_iso8601_utc(s);
    ASSERT_TRUE(t) << s;
    EXPECT_EQ(*t, t0) << s;
    EXPECT_EQ(parse_iso8601_utc_ns(s), t0) << s;
  }
  // Seconds optional (no fraction without them).
  EXPECT_EQ(*parse_iso8601_utc("2026-12-12T21:19"),
            unix_of(year{2026} / 12 / 12, 21 * 3600 + 19 * 60));
  EXPECT_EQ(*parse_iso8601_utc("2026-12-12T21:19Z"), *parse_iso8601_utc("2026-12-12T21:19:00Z"));
  EXPECT_EQ(*parse_iso8601_utc("2026-12-12T21:19+00:00"),
            *parse_iso8601_utc("2026-12-12T21:19:00"));
  const auto f = parse_iso8601("2026-12-12T21:19:47,125Z");
  ASSERT_TRUE(f);
  EXPECT_EQ(f->fraction, "125");
  EXPECT_EQ(f->second, 47);
}

// Each refused form, with what is wrong and where (1-based character).
TEST(UtcTime, OneGrammarRefusedForms) {
  struct Bad {
    const char* text;
    const char* what;  // the start of Iso8601Error::what
    std::size_t at;
  };
  for (const Bad& b : {
           Bad{"", "empty", 1},
           Bad{"   ", "empty", 4},
           Bad{"yesterday", "no date YYYY-MM-DD", 1},
           Bad{"24-03-01T21:30:05", "no date YYYY-MM-DD", 1},
           Bad{"20240301T213005Z", "no date YYYY-MM-DD", 1},  // basic format
           Bad{"2024-W09-5T21:30:05Z", "no date YYYY-MM-DD", 1},
           Bad{"2024-061T21:30:05Z", "no date YYYY-MM-DD", 1},
           Bad{"2024-03-01", "no time of day", 11},
           Bad{"2024-03-01_21:30:05", "no time of day", 11},
           Bad{"2024-03-01T21", "no time hh:mm", 12},
           Bad{"2024-03-01T2130", "no time hh:mm", 12},
           Bad{"2024-03-01T21:30:5Z", "seconds must be two digits", 18},
           Bad{"2024-03-01T21:30.5Z", "unexpected '.5Z' after the time", 17},
           Bad{"2024-03-01T21:30:05.Z", "no digits after the decimal mark", 21},
           Bad{"2024-03-01T21:30:05+01:00", "offset +01:00 is not UTC", 20},
           Bad{"2024-03-01T21:30:05-05", "offset -05 is not UTC", 20},
           Bad{"2024-03-01T21:30:05+00:30", "offset +00:30 is not UTC", 20},
           Bad{"2024-03-01T21:30:05+0", "unexpected '+0' after the time", 20},
           Bad{"2024-03-01T21:30:05+00:0", "unexpected '+00:0'", 20},
           Bad{"2024-03-01T21:30:05junk", "unexpected 'junk' after the time", 20},
           Bad{"2024-03-01T21:30:05Z junk", "unexpected 'Z junk'", 20},
           Bad{"2024-13-01T00:00:00Z", "bad month 13", 6},
           Bad{"2024-00-01T00:00:00Z", "bad month 00", 6},
           Bad{"2024-02-30T00:00:00Z", "bad day of the month (2024-02 has 29 days)", 9},
           Bad{"2023-02-29T00:00:00Z", "bad day of the month (2023-02 has 28 days)", 9},
           Bad{"2024-03-01T24:00:00Z", "bad hour 24", 12},
           Bad{"2024-03-01T12:60:00Z", "bad minute 60", 15},
           Bad{"2024-03-01T12:00:61Z", "bad second 61", 18},
           Bad{"2017-06-30T23:59:60Z", "second 60 is only valid", 18},
           Bad{"2016-12-31T23:58:60Z", "second 60 is only valid", 18},
           Bad{"1969-12-31T23:59:59Z", "year 1969 is outside the years 1970..2261", 1},
           Bad{"2300-01-01T00:00:00Z", "year 2300 is outside the years 1970..2261", 1},
       }) {
    Iso8601Error e;
    EXPECT_FALSE(parse_iso8601(b.text, &e)) << b.text;
    EXPECT_EQ(e.what.rfind(b.what, 0), 0u) << b.text << ": " << e.what;
    EXPECT_EQ(e.at, b.at) << b.text << ": " << e.what;
    EXPECT_EQ(e.year_out_of_range, std::string_view(b.what).rfind("year", 0) == 0) << b.text;
    EXPECT_FALSE(parse_iso8601_utc(b.text)) << b.text;
    const std::string m = e.message(b.text);
    EXPECT_EQ(m, "time '" + std::string(b.text) + "': " + e.what + " at character " +
                     std::to_string(b.at) +
                     " (expected ISO 8601 UTC, e.g. 2026-03-01T21:30:05.25Z)");
    try {
      parse_iso8601_utc_ns(b.text);
      ADD_FAILURE() << b.text;
    } catch (const InputError& x) {
      EXPECT_EQ(x.what(), m);
    }
    // The celestial parser is the same grammar: the same refusal, word for word.
    try {
      parse_utc(b.text);
      ADD_FAILURE() << b.text;
    } catch (const InputError& x) {
      EXPECT_EQ(x.what(), m);
    }
  }
}

// The celestial parser accepts what the time scale accepts, at the same
// instant: its quasi-JD and the integer scale agree to its resolution.
TEST(UtcTime, CelestialParserSeesTheSameTimes) {
  for (const char* s : {"2026-12-12T21:19:47.125Z", "2026-12-12t21:19:47,125z", "2026-12-12 21:19",
                        "2026-12-12T21:19-00:00", "2026-12-12T21:19:47+0000",
                        "2026-12-12T21:19:47+00", " 2026-12-12T21:19:47Z\t", "2017-01-01T00:00:00Z",
                        "1970-01-01T00:00:00Z", "2261-12-31T23:59:59.5Z"}) {
    const auto ns = parse_iso8601_utc(s);
    ASSERT_TRUE(ns) << s;
    UtcTime u;
    ASSERT_NO_THROW(u = parse_utc(s)) << s;
    // From 2017 on the scale is POSIX time; before, it is behind by the
    // leap seconds since (utc_time.hpp), which ERFA's quasi-JD does not count.
    const auto f = *parse_iso8601(s);
    const int behind_s = f.year >= 2017 ? 0 : 37 - 10;
    EXPECT_NEAR(((u.jd1 - 2440587.5) + u.jd2) * 86400.0 - behind_s, ns_to_s(*ns), 1e-4) << s;
  }
  // The leap second: both accept it on its day.
  EXPECT_TRUE(parse_iso8601_utc("2016-12-31T23:59:60.5Z"));
  EXPECT_NO_THROW(parse_utc("2016-12-31T23:59:60.5Z"));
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
  EXPECT_EQ(format_iso8601_utc(*parse_iso8601_utc("1970-01-01T00:00:00.25Z"), 2),
            "1970-01-01T00:00:00.25Z");
  EXPECT_EQ(format_iso8601_utc(*parse_iso8601_utc("2004-03-29T16:01:15.5Z"), 1),
            "2004-03-29T16:01:15.5Z");
}

// GPS − UTC from the IERS table: 13 s in 2004, 17 s in 2016, 18 s since
// 2017-01-01 (IERS Bulletin C 52 and later).
TEST(UtcTime, GpsToUtcLeapSeconds) {
  // GPS week 1264, 144088 s (the NovAtel INSPVA example): 2004-03-29
  // 16:01:28 GPS, 13 leap seconds then.
  EXPECT_EQ(gps_to_unix_utc_ns(1264, 144088.0), *parse_iso8601_utc("2004-03-29T16:01:15Z"));
  // Week 1930 starts at 2017-01-01T00:00:00 GPS, 17 s before the 18th leap
  // second took effect in GPS time: 2016-12-31T23:59:43 UTC.
  EXPECT_EQ(gps_to_unix_utc_ns(1930, 0.0), *parse_iso8601_utc("2016-12-31T23:59:43Z"));
  EXPECT_EQ(gps_to_unix_utc_ns(1930, 18.0), unix_of(year{2017} / 1 / 1, 0));
  // The inserted second is GPS 1930/17…18 s: 23:59:60.x, its own instants.
  EXPECT_EQ(gps_to_unix_utc_ns(1930, 17.25), *parse_iso8601_utc("2016-12-31T23:59:60.25Z"));
  EXPECT_EQ(format_iso8601_utc(gps_to_unix_utc_ns(1930, 17.25), 3), "2016-12-31T23:59:60.250Z");
  EXPECT_EQ(format_iso8601_utc(gps_to_unix_utc_ns(1930, 16.25), 3), "2016-12-31T23:59:59.250Z");
  // 2026-12-12T12:00:00 UTC is 18 s behind GPS.
  const std::int64_t t = unix_of(year{2026} / 12 / 12, 43200);
  const double gps_s = ns_to_s(t - unix_of(year{1980} / 1 / 6)) + 18;
  const int week = static_cast<int>(gps_s / 604800);
  EXPECT_EQ(gps_to_unix_utc_ns(week, gps_s - week * 604800.0), t);
  EXPECT_EQ(gps_ns_since_gps_epoch(t), std::llround(gps_s * 1e9));
  EXPECT_EQ(gps_ns_since_gps_epoch(*parse_iso8601_utc("2016-12-31T23:59:60.25Z")),
            1930 * 604800 * kNsPerS + 17'250'000'000LL);
  EXPECT_EQ(gps_minus_utc_s(unix_of(year{1980} / 1 / 6)), 0);
  EXPECT_EQ(gps_minus_utc_s(unix_of(year{1998} / 6 / 1)), 12);
  EXPECT_EQ(gps_minus_utc_s(unix_of(year{2017} / 1 / 1, 18)), 18);
  EXPECT_EQ(gps_minus_utc_s(unix_of(year{2017} / 1 / 1, 17.9)), 17);
}

// TAI of a UTC label by ERFA (eraDtf2d, eraUtctai: the leap second is
// its own instants there), seconds relative to `ref`'s.
double erfa_tai_s(int y, int mo, int d, int h, int mi, double sec, const double ref[2]) {
  double u1, u2, a1, a2;
  EXPECT_EQ(eraDtf2d("UTC", y, mo, d, h, mi, sec, &u1, &u2), 0);
  EXPECT_EQ(eraUtctai(u1, u2, &a1, &a2), 0);
  return ((a1 - ref[0]) + (a2 - ref[1])) * 86400.0;
}

// Around the leap seconds of 2016-12-31 and 2012-06-30, the differences
// between parsed labels are ERFA's TAI differences (SI seconds elapsed):
// 23:59:60.x is neither folded onto the next second nor smeared; and the
// scale equals POSIX time from 2017-01-01 on.
TEST(UtcTime, LeapSecondHasItsOwnInstants) {
  struct Day {
    int y, mo, d;
  };
  for (const Day day : {Day{2016, 12, 31}, Day{2012, 6, 30}}) {
    double ref[2], a1, a2;
    eraDtf2d("UTC", day.y, day.mo, day.d, 23, 59, 58.0, &ref[0], &ref[1]);
    eraUtctai(ref[0], ref[1], &a1, &a2);
    ref[0] = a1, ref[1] = a2;
    char base[32];
    std::snprintf(base, sizeof base, "%04d-%02d-%02dT23:59:", day.y, day.mo, day.d);
    const std::int64_t t0 = *parse_iso8601_utc(std::string(base) + "58Z");
    EXPECT_EQ(utc_day_length_s(day.y, day.mo, day.d), 86401);
    for (double sec = 58.0; sec < 61.0; sec += 0.125) {
      char text[64];
      std::snprintf(text, sizeof text, "%s%06.3fZ", base, sec);
      const auto t = parse_iso8601_utc(text);
      ASSERT_TRUE(t) << text;
      EXPECT_NEAR(ns_to_s(*t - t0), erfa_tai_s(day.y, day.mo, day.d, 23, 59, sec, ref), 1e-6)
          << text;
      EXPECT_EQ(format_iso8601_utc(*t, 3) + "", std::string(text).substr(0, 23) + "Z") << text;
    }
    // The next day's first seconds continue from 23:59:60.
    const std::int64_t next =
        *parse_iso8601_utc(day.mo == 12 ? "2017-01-01T00:00:00.5Z" : "2012-07-01T00:00:00.5Z");
    EXPECT_EQ(next - t0, 3'500'000'000LL);  // 58 → 59 → 60 → 00:00:00 → .5
  }
  // No second 60 elsewhere.
  EXPECT_EQ(utc_day_length_s(2017, 12, 31), 86400);
  for (const char* s : {"2017-12-31T23:59:60Z", "2016-12-31T23:58:60Z", "2016-12-30T23:59:60Z"})
    EXPECT_FALSE(parse_iso8601_utc(s)) << s;
  // POSIX from the latest leap second on; 1 s less in 2016 (TAI − UTC 36 s).
  EXPECT_EQ(*parse_iso8601_utc("2017-01-01T00:00:00Z"), unix_of(year{2017} / 1 / 1));
  EXPECT_EQ(*parse_iso8601_utc("2016-06-01T00:00:00Z"), unix_of(year{2016} / 6 / 1) - kNsPerS);
  EXPECT_EQ(*utc_ns_from_civil(2016, 12, 31, 86400'500'000'000LL),
            *parse_iso8601_utc("2016-12-31T23:59:60.5Z"));
  EXPECT_FALSE(utc_ns_from_civil(2017, 12, 31, 86400'500'000'000LL));
}

// Years whose nanoseconds would overflow int64 (2262 on) are refused, not
// wrapped (2300 used to come out as 1715).
TEST(UtcTime, DatesOutsideTheRangeAreRefused) {
  bool out = false;
  EXPECT_FALSE(parse_iso8601_utc("2300-01-01T00:00:00Z", &out));
  EXPECT_TRUE(out);
  EXPECT_FALSE(parse_iso8601_utc("1969-12-31T23:59:59Z", &out));
  EXPECT_TRUE(out);
  EXPECT_FALSE(parse_iso8601_utc("2300-13-01T00:00:00Z", &out));
  EXPECT_FALSE(out);  // not a date at all
  const auto last = parse_iso8601_utc("2261-12-31T23:59:59.999999999Z", &out);
  ASSERT_TRUE(last);
  EXPECT_FALSE(out);
  EXPECT_EQ(format_iso8601_utc(*last, 9), "2261-12-31T23:59:59.999999999Z");
  EXPECT_FALSE(utc_ns_from_civil(2262, 1, 1, 0));
}

// The time screen's rule (docs/logs.md "Time order") on its own.
TEST(UtcTime, JudgeTimeStamp) {
  const std::int64_t L = kNsPerS;
  const std::int64_t after[] = {10, 20, 30, 40, 50};
  const std::optional<std::int64_t> at0 = 0;
  // Near the latest: kept whatever follows.
  EXPECT_EQ(judge_time_stamp(at0, L, after, 5, L), TimeVerdict::keep);
  EXPECT_EQ(judge_time_stamp(at0, -L, after, 5, L), TimeVerdict::keep);
  // 1 h ahead, the next ones near the old time: one bad stamp.
  EXPECT_EQ(judge_time_stamp(at0, 3600 * L, after, 5, L), TimeVerdict::outlier);
  EXPECT_EQ(judge_time_stamp(at0, -3600 * L, after, 5, L), TimeVerdict::outlier);
  // A gap: the next ones continue from the new time.
  const std::int64_t resumed[] = {3600 * L + 10, 3600 * L + 20, 30, 3600 * L + 40};
  EXPECT_EQ(judge_time_stamp(at0, 3600 * L, resumed, 4, L), TimeVerdict::keep);
  // Half the next ones is not a majority.
  EXPECT_EQ(judge_time_stamp(at0, 3600 * L, resumed, 2, L), TimeVerdict::keep);
  const std::int64_t half[] = {3600 * L + 10, 20};
  EXPECT_EQ(judge_time_stamp(at0, 3600 * L, half, 2, L), TimeVerdict::outlier);
  // Backwards, confirmed: the log runs back in time.
  const std::int64_t back[] = {-2 * L - 10, -2 * L - 20, -2 * L - 30};
  EXPECT_EQ(judge_time_stamp(at0, -2 * L, back, 3, L), TimeVerdict::backwards);
  // At the start: judged by the ones after it alone; the last stamp needs one.
  EXPECT_EQ(judge_time_stamp(std::nullopt, 3600 * L, after, 5, L), TimeVerdict::outlier);
  EXPECT_EQ(judge_time_stamp(std::nullopt, 0, after, 5, L), TimeVerdict::keep);
  EXPECT_EQ(judge_time_stamp(at0, 3600 * L, after, 0, L), TimeVerdict::outlier);
  // The tolerance grows with the log's interval: 100 × the median.
  const std::int64_t iv[] = {L, L, 3 * L, L / 100};
  EXPECT_EQ(time_screen_limit(L, iv, 4), 100 * L);
  const std::int64_t fast[] = {L / 100, L / 100, L / 50};
  EXPECT_EQ(time_screen_limit(L, fast, 3), L);
}

}  // namespace
}  // namespace tcal
