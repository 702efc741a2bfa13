// NMEA INS logs as real receivers write them (issue 26): the date from RMC
// where there is no ZDA, null fields counted apart from corrupt lines, every
// talker, the $PASHR INS status, fixes without a height, and no line limit
// on the first pass (ins_log.hpp, nmea.hpp). The lines are written here in
// the forms of the receivers' published formats, checksums computed
// independently of the parser.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>
#include <string>

#include "nmea_test_lines.hpp"
#include "tcal/error.hpp"
#include "tcal/ins_log.hpp"
#include "tcal/utc_time.hpp"

namespace tcal {
namespace {

std::string line(const std::string& body) {
  return test::framed(body) + "\r\n";
}
using test::framed;
using test::hhmmss;

std::string pashr(double tod, double heading, int status = 1) {
  char body[160];
  std::snprintf(body, sizeof body, "PASHR,%s,%.2f,T,%+.2f,%+.2f,+0.00,0.010,0.010,0.050,2,%d",
                hhmmss(tod).c_str(), heading, 0.5, -0.25, status);
  return line(body);
}

std::string gga(double tod, const char* talker = "GP", const char* sep = "-12.5") {
  return line(std::string(talker) + "GGA," + hhmmss(tod) +
              ",4352.8000,N,12521.0000,E,4,12,0.8,200.0,M," + sep + "," + (*sep ? "M" : "") + ",,");
}

std::string rmc(double tod, const char* ddmmyy, const char* status = "A") {
  return line("GNRMC," + hhmmss(tod) + "," + status + ",4352.8000,N,12521.0000,E,0.0,0.0," +
              ddmmyy + ",,,A");
}

std::string zda(double tod, int d, int m, int y) {
  char body[80];
  std::snprintf(body, sizeof body, "GPZDA,%s,%02d,%02d,%04d,00,00", hhmmss(tod).c_str(), d, m, y);
  return line(body);
}

std::int64_t at(int y, int m, int d, double tod) {
  return days_from_civil(y, m, d) * 86400 * kNsPerS + std::llround(tod * 1e9);
}

// The counts of a log, for failure messages.
std::string counts(const InsLog& log) {
  std::string t;
  for (const auto& [k, v] : log.corrupt) t += "corrupt " + k + ": " + std::to_string(v) + "; ";
  for (const auto& [k, v] : log.ignored) t += "not used " + k + ": " + std::to_string(v) + "; ";
  return t;
}

InsLog read(const std::string& text, const InsLogOptions& o = {}) {
  std::istringstream in(text);
  return read_ins_log(in, "drive.nmea", o);
}

TEST(NmeaLog, DatedFromRmcWhenThereIsNoZda) {
  // ArduPilot's NMEA output: GGA, RMC and PASHR, no ZDA.
  std::string text;
  for (int k = 0; k < 30; ++k) {
    const double tod = 86395.0 + 0.5 * k;  // across midnight into 2027-01-01
    const double wrapped = std::fmod(tod, 86400.0);
    text += pashr(wrapped, 10.0 + k);
    if (k % 2 == 0) {
      text += gga(wrapped);
      text += rmc(wrapped, tod < 86400 ? "311226" : "010127");
    }
  }
  const InsLog log = read(text);
  ASSERT_EQ(log.attitude.size(), 30u) << counts(log);
  EXPECT_EQ(log.attitude.front().t_utc_ns, at(2026, 12, 31, 86395.0));
  EXPECT_EQ(log.attitude.back().t_utc_ns, at(2027, 1, 1, 9.5));
  EXPECT_EQ(log.position.size(), 15u);
  EXPECT_EQ(log.corrupt_total(), 0u);
  EXPECT_TRUE(log.ignored.empty()) << log.ignored.begin()->first;
}

TEST(NmeaLog, ZdaWinsAndAnRmcRolloverIsReported) {
  // A receiver whose RMC date is 1024 weeks early (the 2019 rollover bug)
  // and whose ZDA is right: the ZDA dates the log, the RMC is counted.
  std::string text;
  for (int k = 0; k < 10; ++k) {
    const double tod = 43200.0 + k;
    text += pashr(tod, 5.0);
    text += rmc(tod, "161006");  // 2006-10-16 = 2026-06-01 − 7168 days
    text += zda(tod, 1, 6, 2026);
  }
  const InsLog log = read(text);
  ASSERT_EQ(log.attitude.size(), 10u);
  EXPECT_EQ(log.attitude.front().t_utc_ns, at(2026, 6, 1, 43200.0));
  bool reported = false;
  for (const auto& [k, v] : log.ignored)
    if (k.find("RMC: date disagrees") == 0 && k.find("7168 days earlier") != std::string::npos &&
        k.find("rollover") != std::string::npos && v == 10)
      reported = true;
  EXPECT_TRUE(reported);
}

TEST(NmeaLog, OneWrongZdaCostsNothing) {
  // One ZDA with the wrong year: rejected and counted; every PASHR dated.
  std::string text;
  for (int k = 0; k < 20; ++k) {
    const double tod = 3600.0 + 0.5 * k;
    text += pashr(tod, 1.0 + k);
    if (k % 2 == 0) text += zda(tod, 1, 6, k == 8 ? 2025 : 2026);
  }
  const InsLog log = read(text);
  ASSERT_EQ(log.attitude.size(), 20u);
  for (std::size_t k = 0; k < 20; ++k)
    EXPECT_EQ(log.attitude[k].t_utc_ns, at(2026, 6, 1, 3600.0 + 0.5 * static_cast<double>(k)));
  std::size_t rejected = 0;
  for (const auto& [k, v] : log.ignored)
    if (k.find("ZDA: date far from the log's running date (365 days earlier") == 0) rejected += v;
  EXPECT_EQ(rejected, 1u);
}

TEST(NmeaLog, NullFieldsAreCountedApartFromCorruptLines) {
  std::string text = zda(100.0, 2, 3, 2026);
  text += line("GPGGA,,,,,,0,00,99.99,,,,,,");  // gpsd: a receiver without a fix
  text += line("GPHDT,,T");
  text += line("GPGGA,000100.50,,,,,0,,,,,,,,");
  text += pashr(100.0, 1.0) + pashr(100.5, 2.0) + gga(100.0) + gga(100.5);
  const InsLog log = read(text);
  EXPECT_EQ(log.corrupt_total(), 0u);
  EXPECT_EQ(log.attitude.size(), 2u);
  EXPECT_EQ(log.ignored.at("GGA: no data (no fix)"), 2u);
  EXPECT_EQ(log.ignored.at("HDT: no data (empty heading)"), 1u);
}

// Text after a sentence's "*hh" (issue 30: a breakage that accepted it
// passed the suite): the reader counts such a line corrupt and takes none
// of its data, whatever follows (blanks, digits, words), while a second
// sentence after it ('$' starts one) is read as its own.
TEST(NmeaLog, TextAfterTheChecksumIsRefused) {
  std::string text = zda(100.0, 2, 3, 2026);
  for (const char* after : {" junk", "0", "1F", ",x", " 0"}) {
    std::string s = pashr(100.5, 7.0);
    s.insert(s.size() - 2, after);  // before the CR LF
    text += s;
  }
  text += pashr(101.0, 1.0) + pashr(101.5, 2.0);
  std::string two = pashr(102.0, 3.0);
  two.insert(two.size() - 2, pashr(102.5, 4.0).substr(0, pashr(102.5, 4.0).size() - 2));
  text += two;
  const InsLog log = read(text);
  EXPECT_EQ(log.corrupt.at("PASHR: text after the checksum"), 5u) << counts(log);
  EXPECT_EQ(log.corrupt_total(), 5u) << counts(log);
  ASSERT_EQ(log.attitude.size(), 4u) << counts(log);
  for (const auto& a : log.attitude) EXPECT_NE(a.attitude.heading_deg, 7.0);
}

TEST(NmeaLog, CommentsAndEncapsulatedSentencesAreNotCorrupt) {
  // A logger's '#' header, and an AIS sentence from the same multiplexer.
  std::string text = "# Name: a drive\n# Chipset: SPAN\n" + zda(100.0, 2, 3, 2026);
  text += "!AIVDM,1,1,,B,177KQJ5000G?tO`K>RA1wUbN0TKH,0*5C\r\n";
  text += pashr(100.0, 1.0) + pashr(100.5, 2.0);
  const InsLog log = read(text);
  EXPECT_EQ(log.corrupt_total(), 0u);
  EXPECT_EQ(log.ignored.at("comment line (#)"), 2u);
  EXPECT_EQ(log.ignored.at("VDM: not used"), 1u);
  EXPECT_EQ(log.attitude.size(), 2u);
}

TEST(NmeaLog, RawCapturesAsTheyCome) {
  // CR-only line ends, two sentences run together, a byte-order mark and
  // serial noise before a sentence, Ashtech's own $PASHR messages.
  auto cr = [](std::string l) {
    l.pop_back();  // "\r\n" → "\r"
    return l;
  };
  std::string text = "\xEF\xBB\xBF" + cr(zda(100.0, 2, 3, 2026)) + cr(pashr(100.0, 1.0));
  std::string two = pashr(100.5, 2.0);
  two.resize(two.size() - 2);  // no line end: the next sentence follows at once
  text += two + pashr(101.0, 3.0);
  text += std::string("\x00\x13", 2) + pashr(101.5, 4.0);
  text += "xq7" + pashr(102.0, 5.0);  // text before a sentence: corrupt, the sentence read
  text += line("PASHR,POS,0,10,123516.50,3723.1234,N,12202.5678,W,00012.123,,") +
          line("PASHR,ATT,123516.50,123.45,-1.23,0.56,0.0012,0.0034,0");
  const InsLog log = read(text);
  ASSERT_EQ(log.attitude.size(), 5u);
  for (std::size_t k = 0; k < 5; ++k)
    EXPECT_DOUBLE_EQ(log.attitude[k].attitude.heading_deg, 1.0 + static_cast<double>(k));
  EXPECT_EQ(log.corrupt_total(), 1u);
  EXPECT_EQ(log.corrupt.at("?: text outside a sentence"), 1u);
  EXPECT_EQ(log.ignored.at("PASHR,POS: not used"), 1u);
  EXPECT_EQ(log.ignored.at("PASHR,ATT: not used"), 1u);
}

TEST(NmeaLog, AFixWithoutSeparationKeepsItsPosition) {
  // POS MV's $INGGA, with the geoid separation left empty.
  std::string text = zda(100.0, 2, 3, 2026);
  for (int k = 0; k < 4; ++k) text += pashr(100.0 + 0.5 * k, 1.0) + gga(100.0 + 0.5 * k, "IN", "");
  const InsLog log = read(text);
  ASSERT_EQ(log.position.size(), 4u);
  EXPECT_NEAR(log.position[0].position.lat_deg, 43.88, 1e-12);
  EXPECT_NEAR(log.position[0].position.lon_deg, 125.35, 1e-12);
  EXPECT_FALSE(log.position[0].height_known);
  InsInterpolator interp(log, /*max_gap_s=*/1.0);
  const InsQuery q = interp.at(at(2026, 3, 2, 100.25));
  ASSERT_EQ(q.status, InsLookup::ok);
  ASSERT_TRUE(q.state.position);
  EXPECT_FALSE(q.state.height_known);
  EXPECT_NEAR(q.state.position->lat_deg, 43.88, 1e-12);
}

TEST(NmeaLog, PashrStatusIsTheUsersChoice) {
  // An OxTS-style writer leaves the INS status field 0.
  std::string text = zda(100.0, 2, 3, 2026);
  for (int k = 0; k < 10; ++k) text += pashr(100.0 + 0.1 * k, 16.0 * 0.1 * k, 0);
  try {
    (void)read(text);
    FAIL() << "status 0 accepted by default";
  } catch (const InputError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("10 $PASHR lines were skipped for their INS status"), std::string::npos) << m;
    EXPECT_NE(m.find("--pashr-status"), std::string::npos) << m;
  }
  InsLogOptions any;
  any.pashr_status = nmea::PashrStatusFilter::parse("any");
  const InsLog log = read(text, any);
  ASSERT_EQ(log.attitude.size(), 10u);
  EXPECT_NEAR(log.attitude[9].attitude.heading_deg, 14.4, 1e-9);
}

TEST(NmeaLog, NoLineLimitOnTheFirstPass) {
  // The first fix after 6000 lines, the first ZDA after 8000: positions are
  // found, and the lines before the ZDA are dated without waiting.
  std::string text;
  for (int k = 0; k < 9000; ++k) {
    const double tod = 36000.0 + 0.01 * k;
    text += pashr(tod, 1.0);
    if (k >= 6000 && k % 10 == 0) text += gga(tod);
    if (k == 8000) text += zda(tod, 5, 5, 2026);
  }
  std::istringstream in(text);
  InsLogReader reader(in, "late.nmea");
  EXPECT_TRUE(reader.has_positions());
  InsSample s;
  ASSERT_TRUE(reader.next(s));
  EXPECT_EQ(s.t_utc_ns, at(2026, 5, 5, 36000.0));
}

TEST(NmeaLog, LeapSecondLinesHaveTheirOwnInstants) {
  // 2016-12-31 ended with 23:59:60 (IERS Bulletin C 52): on tcal's time
  // scale (utc_time.hpp) its lines have their own instants, between the
  // seconds around it; a second 60 on another day does not exist.
  std::string text = zda(86399.0, 31, 12, 2016);
  text += pashr(86399.5, 1.0) + pashr(86400.0, 2.0) + pashr(86400.5, 3.0);
  text += pashr(0.0, 4.0) + pashr(0.5, 5.0);
  const InsLog log = read(text);
  ASSERT_EQ(log.attitude.size(), 5u);
  const auto at_ns = [](int y, int m, int d, double s) {
    return *utc_ns_from_civil(y, m, d, std::llround(s * 1e9));
  };
  EXPECT_EQ(log.attitude[0].t_utc_ns, at_ns(2016, 12, 31, 86399.5));
  EXPECT_EQ(log.attitude[1].t_utc_ns, at_ns(2016, 12, 31, 86400.0));
  EXPECT_EQ(log.attitude[3].t_utc_ns, at_ns(2017, 1, 1, 0.0));
  for (std::size_t k = 1; k < 5; ++k)
    EXPECT_EQ(log.attitude[k].t_utc_ns - log.attitude[k - 1].t_utc_ns, 500000000) << k;
  EXPECT_DOUBLE_EQ(log.attitude[3].attitude.heading_deg, 4.0);
  std::string other =
      zda(86399.0, 30, 12, 2016) + pashr(86399.5, 1.0) + pashr(86400.0, 2.0) + pashr(0.0, 3.0);
  const InsLog o = read(other);
  EXPECT_EQ(o.attitude.size(), 2u) << counts(o);
  EXPECT_EQ(o.corrupt.count("PASHR: second 60 on a day without a leap second"), 1u) << counts(o);
}

}  // namespace
}  // namespace tcal

namespace tcal {
namespace {

TEST(NmeaLog, OneAttitudeEpochServesARowAtIt) {
  // A log of one attitude epoch (and one fix) wrote nothing even for a row
  // at its very time (issue 26); its rates are unknown.
  const std::string text = zda(100.0, 2, 3, 2026) + pashr(100.0, 7.0) + gga(100.0);
  const InsLog log = read(text);
  ASSERT_EQ(log.attitude.size(), 1u);
  const InsInterpolator interp(log);
  const InsQuery q = interp.at(at(2026, 3, 2, 100.0));
  ASSERT_EQ(q.status, InsLookup::ok);
  EXPECT_DOUBLE_EQ(q.state.attitude.heading_deg, 7.0);
  EXPECT_FALSE(q.state.rates_known);
  ASSERT_TRUE(q.state.position);
  EXPECT_NEAR(q.state.position->h_m, 187.5, 1e-9);
  EXPECT_EQ(interp.at(at(2026, 3, 2, 100.001)).status, InsLookup::outside);
  // Two epochs: rates as before.
  const InsLog two = read(text + pashr(100.1, 8.0) + gga(100.1));
  const InsQuery r = InsInterpolator(two).at(at(2026, 3, 2, 100.05));
  ASSERT_EQ(r.status, InsLookup::ok);
  EXPECT_TRUE(r.state.rates_known);
  EXPECT_NEAR(r.state.rate_deg_s[0], 10.0, 1e-6);
}

}  // namespace
}  // namespace tcal
