// NMEA 0183 sentences (nmea.hpp). Test lines follow the field lists of
// NMEA 0183 v4.11 (GGA, ZDA, HDT) and of the NovAtel OEM7 Commands and Logs
// Reference Manual (PASHR, GPGGA, GPZDA, GPHDT); checksums are computed
// here independently.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numeric>
#include <string>
#include <variant>
#include <vector>

#include "tcal/nmea.hpp"
#include "tcal/utc_time.hpp"
#include "nmea_test_lines.hpp"

namespace tcal::nmea {
namespace {

using test::framed;
using test::midnight;
using test::ns;


// "$" + body + "*hh": the XOR of the body's bytes, written independently of
// the parser with std::accumulate.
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
  EXPECT_NEAR(*g.ellipsoidal_height_m(), 545.4 + 46.9, 1e-9);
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
      parse_sentence(framed("GPGSV,3,1,11,03,03,111,00,04,15,270,00,06,01,010,00,13,06,292,00"))
          .status,
      Status::unsupported);
  EXPECT_EQ(parse_sentence("garbage").status, Status::corrupt);
}

TEST(Nmea, DateRules) {
  // Lines at 23:59:59.5 and 00:00:00.5 before the first ZDA (00:00:01 on
  // 2026-01-01): the first is later in the day than the ZDA, so it is on
  // 2025-12-31; then a line every 30 min through the day, the time of day
  // falls by 24 h − 1 s at the next midnight, and a later ZDA confirms the
  // date. (Lines hours apart are a jump the next line must confirm: a log
  // writes a line a second or more often.)
  std::vector<TimeOfDayStamp> s{{86399.5, {}}, {0.5, {}}, {1.0, Zda{1.0, 2026, 1, 1}}};
  for (int k = 1; k < 48; ++k) s.push_back({1800.0 * k, {}});
  const std::size_t late = s.size();
  s.push_back({86399.9, {}});
  s.push_back({0.1, {}});
  s.push_back({3600.0, {}});
  s.push_back({3601.0, Zda{3601.0, 2026, 1, 2}});
  s.push_back({3602.0, {}});
  const auto t = assign_utc(s);
  ASSERT_TRUE(t);
  EXPECT_EQ((*t)[0].value(), midnight(2025, 12, 31) + ns(86399.5));
  EXPECT_EQ((*t)[1].value(), midnight(2026, 1, 1) + ns(0.5));
  EXPECT_EQ((*t)[2].value(), midnight(2026, 1, 1) + ns(1.0));
  EXPECT_EQ((*t)[late - 1].value(), midnight(2026, 1, 1) + ns(1800.0 * 47));
  EXPECT_EQ((*t)[late].value(), midnight(2026, 1, 1) + ns(86399.9));
  EXPECT_EQ((*t)[late + 1].value(), midnight(2026, 1, 2) + ns(0.1));
  EXPECT_EQ((*t)[late + 2].value(), midnight(2026, 1, 2) + ns(3600.0));
  EXPECT_EQ((*t)[late + 4].value(), midnight(2026, 1, 2) + ns(3602.0));
  // A small step back (out-of-order line, < 12 h) is not a midnight.
  const auto u = assign_utc({{10.0, Zda{10.0, 2026, 3, 1}}, {9.0, {}}});
  EXPECT_EQ((*u)[1].value(), midnight(2026, 3, 1) + ns(9.0));
  EXPECT_FALSE(assign_utc({{1.0, {}}, {2.0, {}}}));
  // A gap of 5 h, then the log goes on: the jump is confirmed by the line
  // after it, and the date follows it across the next midnight.
  UtcDater g(Zda{70000.0, 2026, 3, 1});
  EXPECT_EQ(g.push({88000.0 - 86400.0 + 0.0, {}}).value(), midnight(2026, 3, 2) + ns(1600.0));
  EXPECT_EQ(g.push({1601.0, {}}).value(), midnight(2026, 3, 2) + ns(1601.0));
  EXPECT_EQ(g.push({43200.0 + 1601.0, {}}).value(), midnight(2026, 3, 2) + ns(44801.0));
}

TEST(Nmea, EveryTalker) {
  // The same approved sentences from every talker: GPS, GNSS, GLONASS,
  // Galileo, BeiDou, integrated navigation (POS MV, Seapath), gyro.
  for (const char* talker : {"GP", "GN", "GL", "GA", "GB", "IN", "HE"}) {
    const std::string t(talker);
    const ParseResult g =
        parse_sentence(framed(t + "GGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"));
    EXPECT_EQ(g.status, Status::ok) << t;
    EXPECT_EQ(g.type, "GGA");
    EXPECT_EQ(parse_sentence(framed(t + "ZDA,201530.00,04,07,2002,00,00")).status, Status::ok) << t;
    EXPECT_EQ(parse_sentence(framed(t + "HDT,274.07,T")).status, Status::ok) << t;
    EXPECT_EQ(
        parse_sentence(framed(t + "RMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"))
            .status,
        Status::ok)
        << t;
  }
  // A lower-case or numeric talker is not a talker.
  EXPECT_NE(parse_sentence(framed("gpGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,46.9,M,,"))
                .status,
            Status::ok);
}

TEST(Nmea, NullFieldsAreNoDataNotCorrupt) {
  // gpsd's captures of receivers without a fix, and a gyro without heading.
  for (const char* body :
       {"GPGGA,,,,,,0,00,99.99,,,,,,", "GPGGA,172814.0,,,,,0,,,,,,,,",
        "GNGGA,172814.0,3723.46587704,N,12202.26957864,W,,,,,,,,,", "GPHDT,,T", "GPZDA,,,,,,",
        "GPRMC,,V,,,,,,,,,,N", "PASHR,,,,,,,,,,,", "PASHR,123816.80,,T,,,,,,,,"}) {
    const ParseResult r = parse_sentence(framed(body));
    EXPECT_EQ(r.status, Status::no_data) << body << ": " << r.problem;
    EXPECT_FALSE(r.problem.empty());
  }
  // A fix without geoid separation (and POS MV's $INGGA without altitude
  // either) keeps its latitude and longitude; the height is unknown.
  const ParseResult a =
      parse_sentence(framed("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,,,,"));
  ASSERT_EQ(a.status, Status::ok) << a.problem;
  const Gga& ga = std::get<Gga>(*a.sentence);
  EXPECT_NEAR(ga.lat_deg, 48 + 7.038 / 60, 1e-12);
  EXPECT_NEAR(ga.lon_deg, 11 + 31.0 / 60, 1e-12);
  EXPECT_EQ(ga.altitude_m, 545.4);
  EXPECT_FALSE(ga.geoid_separation_m);
  EXPECT_FALSE(ga.ellipsoidal_height_m());
  const ParseResult b =
      parse_sentence(framed("INGGA,123519.000,4807.03800,S,01131.00000,W,2,10,0.9,,,,,1.0,0000"));
  ASSERT_EQ(b.status, Status::ok) << b.problem;
  EXPECT_NEAR(std::get<Gga>(*b.sentence).lat_deg, -(48 + 7.038 / 60), 1e-12);
  EXPECT_NEAR(std::get<Gga>(*b.sentence).lon_deg, -(11 + 31.0 / 60), 1e-12);
  EXPECT_FALSE(std::get<Gga>(*b.sentence).ellipsoidal_height_m());
  // A value that is present but wrong is still corrupt.
  EXPECT_EQ(
      parse_sentence(framed("GPGGA,123519,4807.038,N,01131.000,E,1,08,0.9,545.4,M,4x,M,,")).problem,
      "bad geoid separation");
  EXPECT_EQ(parse_sentence(framed("GPHDT,x,T")).status, Status::corrupt);
}

TEST(Nmea, RmcDate) {
  // NMEA 2.0 (12 fields), 2.3 (mode indicator), 4.1 (navigational status).
  const ParseResult r20 =
      parse_sentence(framed("GPRMC,123519,A,4807.038,N,01131.000,E,022.4,084.4,230394,003.1,W"));
  ASSERT_EQ(r20.status, Status::ok) << r20.problem;
  const Rmc& m = std::get<Rmc>(*r20.sentence);
  EXPECT_TRUE(m.valid);
  EXPECT_EQ(m.date.year, 1994);
  EXPECT_EQ(m.date.month, 3);
  EXPECT_EQ(m.date.day, 23);
  EXPECT_DOUBLE_EQ(m.date.time_of_day_s, 12 * 3600 + 35 * 60 + 19);
  const ParseResult r23 =
      parse_sentence(framed("GNRMC,001031.00,A,4404.13993,N,12118.86023,W,0.146,,100117,,,A"));
  ASSERT_EQ(r23.status, Status::ok) << r23.problem;
  EXPECT_EQ(std::get<Rmc>(*r23.sentence).date.year, 2017);
  EXPECT_EQ(std::get<Rmc>(*r23.sentence).date.month, 1);
  EXPECT_EQ(std::get<Rmc>(*r23.sentence).date.day, 10);
  const ParseResult r41 =
      parse_sentence(framed("GNRMC,235959.50,A,4404.13993,N,12118.86023,W,0.146,,311279,,,D,V"));
  ASSERT_EQ(r41.status, Status::ok) << r41.problem;
  EXPECT_EQ(std::get<Rmc>(*r41.sentence).date.year, 1979 + 100);
  // Status V, or mode N (data not valid): read, but not valid.
  EXPECT_FALSE(
      std::get<Rmc>(*parse_sentence(framed("GPRMC,123519,V,,,,,,,230394,,,N")).sentence).valid);
  EXPECT_FALSE(std::get<Rmc>(*parse_sentence(framed("GPRMC,123519,A,4807.038,N,01131.000,E,0,0,"
                                                    "230394,,,N"))
                                  .sentence)
                   .valid);
  EXPECT_EQ(parse_sentence(framed("GPRMC,123519,A,4807.038,N,01131.000,E,0,0,300219,,")).problem,
            "bad date");
  EXPECT_EQ(parse_sentence(framed("GPRMC,123519,X,4807.038,N,01131.000,E,0,0,230394,,")).problem,
            "bad status");
}

TEST(Nmea, OneNumberSyntaxAndNothingAfterTheChecksum) {
  // The CSV reader's syntax (number.hpp): a second sign or hexadecimal is
  // not a number, in NMEA fields too.
  EXPECT_EQ(parse_sentence(framed("PASHR,123816.80,312.95,T,+-27.17,+1.25")).problem, "bad roll");
  EXPECT_EQ(parse_sentence(framed("PASHR,123816.80,0x10,T,-3.51,+1.25")).problem, "bad heading");
  EXPECT_EQ(parse_sentence(framed("GPHDT,nan,T")).status, Status::corrupt);
  const std::string good = framed("GPHDT,274.07,T");
  EXPECT_EQ(parse_sentence(good).status, Status::ok);
  EXPECT_EQ(parse_sentence(good + " junk").problem, "text after the checksum");
  EXPECT_EQ(parse_sentence(good + "0").problem, "text after the checksum");
}

TEST(Nmea, DateWithinTwelveHours) {
  // A line 55 s after 17:06:00 in time but before the ZDA in the file is
  // on the ZDA's day (reproduced bug: it was dated the day before).
  const auto t = assign_utc({{17 * 3600 + 6 * 60 + 55.0, {}},
                             {17 * 3600 + 6 * 60.0, Zda{17 * 3600 + 6 * 60.0, 2026, 5, 4}}});
  ASSERT_TRUE(t);
  EXPECT_EQ((*t)[0].value(), midnight(2026, 5, 4) + ns(17 * 3600 + 6 * 60 + 55.0));
  // A line written just after midnight, then one from just before it (a
  // line out of order): the second is on the day before.
  const auto u = assign_utc({{1.0, Zda{1.0, 2026, 5, 4}}, {86399.0, {}}, {2.0, {}}});
  EXPECT_EQ((*u)[1].value(), midnight(2026, 5, 3) + ns(86399.0));
  EXPECT_EQ((*u)[2].value(), midnight(2026, 5, 4) + ns(2.0));
}

TEST(Nmea, ADateThatDisagreesIsRejected) {
  // ZDA every second; one with the wrong year in the middle: rejected, the
  // lines around it keep the log's date.
  std::vector<TimeOfDayStamp> s;
  for (int k = 0; k < 10; ++k) {
    const double tod = 3600.0 + k;
    s.push_back({tod, Zda{tod, k == 5 ? 2027 : 2026, 6, 1}});
    s.push_back({tod + 0.5, {}});
  }
  const auto t = assign_utc(s);
  ASSERT_TRUE(t);
  for (std::size_t k = 0; k < s.size(); ++k)
    EXPECT_EQ((*t)[k].value(), midnight(2026, 6, 1) + ns(s[k].time_of_day_s)) << k;
  UtcDater d(Zda{3600.0, 2026, 6, 1});
  UtcDater::DateVerdict v{};
  d.push({3601.0, Zda{3601.0, 2026, 6, 1}}, &v);
  EXPECT_EQ(v, UtcDater::DateVerdict::agrees);
  d.push({3602.0, Zda{3602.0, 2026, 6, 2}}, &v);
  EXPECT_EQ(v, UtcDater::DateVerdict::rejected);
  EXPECT_EQ(d.last_rejected_days(), 1);
  // A second one is still rejected (a receiver late with its date after
  // midnight says it for a second or two); three or more in a row over a
  // minute change the date.
  EXPECT_EQ(d.push({3603.0, Zda{3603.0, 2026, 6, 2}}, &v).value(), midnight(2026, 6, 1) + ns(3603.0));
  EXPECT_EQ(v, UtcDater::DateVerdict::rejected);
  // The third within a minute of the first is still rejected (a receiver
  // late with its date at 10 Hz says it ten times in one second).
  EXPECT_EQ(d.push({3604.0, Zda{3604.0, 2026, 6, 2}}, &v).value(), midnight(2026, 6, 1) + ns(3604.0));
  EXPECT_EQ(v, UtcDater::DateVerdict::rejected);
  for (double tod = 3605.0; tod <= 3662.0; tod += 1.0) d.push({tod, Zda{tod, 2026, 6, 2}}, &v);
  EXPECT_EQ(v, UtcDater::DateVerdict::changed);
  EXPECT_EQ(d.push({3662.5, {}}).value(), midnight(2026, 6, 2) + ns(3662.5));
  // Two wrong dates, then the right one: nothing changes.
  UtcDater e(Zda{3600.0, 2026, 6, 1});
  e.push({3601.0, Zda{3601.0, 2026, 5, 31}}, &v);
  e.push({3602.0, Zda{3602.0, 2026, 5, 31}}, &v);
  EXPECT_EQ(v, UtcDater::DateVerdict::rejected);
  EXPECT_EQ(e.push({3603.0, Zda{3603.0, 2026, 6, 1}}, &v).value(), midnight(2026, 6, 1) + ns(3603.0));
  EXPECT_EQ(v, UtcDater::DateVerdict::agrees);
}

TEST(Nmea, AnchorIsAConfirmedDate) {
  // The first ZDA is 1024 weeks early (a receiver's week rollover); the
  // next two agree: the anchor is the second.
  DateAnchorFinder f;
  EXPECT_FALSE(f.push(Zda{10.0, 2006, 10, 16}));
  EXPECT_FALSE(f.push(Zda{11.0, 2026, 6, 1}));
  EXPECT_TRUE(f.push(Zda{12.0, 2026, 6, 1}));
  ASSERT_TRUE(f.anchor());
  EXPECT_EQ(f.anchor()->year, 2026);
  EXPECT_DOUBLE_EQ(f.anchor()->time_of_day_s, 11.0);
  EXPECT_EQ(f.rejected(), 1);
  // 2006-10-16 is 7168 days (1024 weeks) before 2026-06-01.
  EXPECT_EQ(days_from_civil(2026, 6, 1) - days_from_civil(2006, 10, 16), 7168);
  // One date line alone is the anchor; none, no anchor.
  DateAnchorFinder one;
  one.push(Zda{5.0, 2026, 1, 1});
  EXPECT_EQ(one.anchor()->day, 1);
  EXPECT_FALSE(DateAnchorFinder().anchor());
}

TEST(Nmea, PashrStatusFilter) {
  const PashrStatusFilter novatel;  // the default
  EXPECT_TRUE(novatel.accepts(1));
  EXPECT_FALSE(novatel.accepts(0));
  EXPECT_TRUE(novatel.accepts(std::nullopt));  // a writer without the field
  EXPECT_TRUE(PashrStatusFilter::parse("any").accepts(0));
  const auto trimble = PashrStatusFilter::parse("trimble");
  EXPECT_TRUE(trimble.accepts(4));
  EXPECT_FALSE(trimble.accepts(0));
  const auto list = PashrStatusFilter::parse("0,2");
  EXPECT_TRUE(list.accepts(0));
  EXPECT_TRUE(list.accepts(2));
  EXPECT_FALSE(list.accepts(1));
  EXPECT_THROW(PashrStatusFilter::parse("aligned"), std::invalid_argument);
  EXPECT_THROW(PashrStatusFilter::parse("1,"), std::invalid_argument);
  EXPECT_THROW(PashrStatusFilter::parse("+-1"), std::invalid_argument);
}

}  // namespace
}  // namespace tcal::nmea
