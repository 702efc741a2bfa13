// INS logs: format detection, reading, SLERP interpolation, gaps, rates
// (ins_log.hpp).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <numeric>
#include <random>
#include <sstream>

#include "tcal/angle.hpp"
#include "tcal/drive_log.hpp"
#include "tcal/error.hpp"
#include "tcal/ins_log.hpp"
#include "tcal/novatel.hpp"
#include "tcal/utc_time.hpp"
#include "nmea_test_lines.hpp"
#include "test_support.hpp"

namespace tcal {
namespace {

std::string nmea(const std::string& body) { return test::framed(body) + "\r\n"; }
using test::hhmmss;
using test::midnight;
using test::ns;


TEST(InsLog, ReadsNmeaAcrossMidnight) {
  // 10 Hz $PASHR from 23:59:59.0 to 00:00:01.0, one GGA per second, a ZDA
  // after midnight, and corrupt and foreign lines.
  std::string text;
  for (int k = 0; k <= 20; ++k) {
    const double tod = std::fmod(86399.0 + 0.1 * k, 86400.0);
    char body[160];
    std::snprintf(body, sizeof body, "PASHR,%s,%.2f,T,%+.2f,%+.2f,+0.00,0.010,0.010,0.050,2,1",
                  hhmmss(tod).c_str(), 10.0 + k, 0.5, -0.25);
    text += nmea(body);
    if (k % 10 == 0)
      text += nmea("GPGGA," + hhmmss(tod) + ",4352.8000,N,12521.0000,E,4,12,0.8,200.0,M,-12.5,M,,");
    if (k == 15) text += nmea("GPZDA," + hhmmss(tod) + ",01,01,2027,00,00");
  }
  text += "$PASHR,000001.10,30.00,T,+0.50,-0.25,+0.00*00\r\n";  // bad checksum
  text += "$PASHR,000001.20,30.00,T,+0.50\r\n";                 // truncated
  text += nmea("GPRMC,000001.30,A,4352.8,N,12521.0,E,0.0,0.0,010127,,");
  text += nmea("GPHDT,30.00,T");
  std::istringstream in(text);
  const InsLog log = read_ins_log(in, "drive.nmea");
  EXPECT_EQ(log.format, InsLogFormat::nmea);
  ASSERT_EQ(log.attitude.size(), 21u);
  ASSERT_EQ(log.position.size(), 3u);
  EXPECT_EQ(log.attitude.front().t_utc_ns, midnight(2026, 12, 31) + ns(86399.0));
  EXPECT_EQ(log.attitude.back().t_utc_ns, midnight(2027, 1, 1) + ns(1.0));
  for (std::size_t k = 1; k < log.attitude.size(); ++k)
    EXPECT_EQ(log.attitude[k].t_utc_ns - log.attitude[k - 1].t_utc_ns, ns(0.1));
  EXPECT_DOUBLE_EQ(log.attitude[3].attitude.heading_deg, 13.0);
  EXPECT_DOUBLE_EQ(log.attitude[3].attitude.roll_deg, 0.5);
  EXPECT_DOUBLE_EQ(log.attitude[3].attitude.pitch_deg, -0.25);
  EXPECT_NEAR(log.position[0].position.h_m, 200.0 - 12.5, 1e-9);
  EXPECT_NEAR(log.position[0].position.lat_deg, 43.88, 1e-12);
  EXPECT_EQ(log.corrupt_total(), 2u);
  EXPECT_EQ(log.corrupt.at("PASHR: bad checksum"), 1u);
  EXPECT_EQ(log.corrupt.at("PASHR: no checksum"), 1u);
  // The RMC's date agrees with the ZDA's: a check, counted nowhere.
  EXPECT_EQ(log.ignored.count("RMC: not used"), 0u);
  EXPECT_EQ(log.ignored.at("HDT: heading taken from $PASHR"), 1u);
}

TEST(InsLog, NmeaWithoutZdaOrAttitudeIsAnError) {
  std::istringstream no_zda(nmea("PASHR,120000.00,10.00,T,+0.50,-0.25,+0.00,0.01,0.01,0.05,2,1"));
  try {
    (void)read_ins_log(no_zda, "a.nmea");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("a.nmea"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("ZDA"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("RMC"), std::string::npos);
  }
  std::istringstream junk("$GPGGA,bad*00\n$PASHR*11\n");
  EXPECT_THROW((void)read_ins_log(junk, "b.nmea"), InputError);
  std::istringstream empty("");
  EXPECT_THROW((void)read_ins_log(empty, "c.csv"), InputError);
}

std::string novatel_line(int week, double sow, double roll, double pitch, double az) {
  char body[400];
  std::snprintf(body, sizeof body,
                "INSPVAA,COM1,0,31.0,FINESTEERING,%d,%.3f,02040000,5615,1541;%d,%.9f,43.880000000,"
                "125.350000000,220.000,0.1,0.2,0.0,%.9f,%.9f,%.9f,INS_SOLUTION_GOOD",
                week, sow, week, sow, roll, pitch, az);
  char crc[16];
  std::snprintf(crc, sizeof crc, "*%08x", novatel::crc32(body));
  return std::string("#") + body + crc + "\r\n";
}

TEST(InsLog, ReadsNovatel) {
  std::string text = "#BESTPOSA,COM1,0,31.0,FINESTEERING,2200,1.0,0,0,0;x*00000000\r\n";
  for (int k = 0; k < 5; ++k)
    text += novatel_line(2200, 100.0 + 0.05 * k, 1.5, -2.0, std::fmod(350.0 + 5 * k, 360.0));
  std::istringstream in(text);
  const InsLog log = read_ins_log(in, "span.log");
  EXPECT_EQ(log.format, InsLogFormat::novatel);
  ASSERT_EQ(log.attitude.size(), 5u);
  EXPECT_EQ(log.corrupt_total(), 1u);  // the BESTPOSA has a bad CRC
  EXPECT_DOUBLE_EQ(log.attitude[0].attitude.heading_deg, 350.0);
  EXPECT_DOUBLE_EQ(log.attitude[3].attitude.heading_deg, 5.0);
  EXPECT_DOUBLE_EQ(log.attitude[0].attitude.roll_deg, 1.5);
  EXPECT_DOUBLE_EQ(log.attitude[0].attitude.pitch_deg, -2.0);
  EXPECT_EQ(log.attitude[0].t_utc_ns, gps_to_unix_utc_ns(2200, 100.0));
  EXPECT_EQ(log.position.size(), 5u);
  EXPECT_DOUBLE_EQ(log.position[0].position.h_m, 220.0);
}

// A 100 Hz $PASHR log from 2027-01-01T00:00:00 (one ZDA first), heading
// 10°/s × t; sample `bad` (when ≥ 0) stamped `shift_s` off.
std::string pashr_log(int n, int bad = -1, double shift_s = 0) {
  std::string text = nmea("GPZDA,000000.00,01,01,2027,00,00");
  for (int k = 0; k < n; ++k) {
    char body[160];
    std::snprintf(body, sizeof body, "PASHR,%s,%.2f,T,+0.50,-0.25,+0.00,0.010,0.010,0.050,2,1",
                  hhmmss(0.01 * k + (k == bad ? shift_s : 0.0)).c_str(), std::fmod(0.1 * k, 360.0));
    text += nmea(body);
  }
  return text;
}

// A 100 Hz INSPVAA log, week 2200, heading 10°/s × (sow − sow0); sample
// `bad` in week 2201.
std::string inspva_log(int n, double sow0, int bad = -1) {
  std::string text;
  for (int k = 0; k < n; ++k)
    text += novatel_line(k == bad ? 2201 : 2200, sow0 + 0.01 * k, 0.5, -0.25,
                         std::fmod(0.1 * k, 360.0));
  return text;
}

// Issue 25: one line stamped far from its neighbours (a valid $PASHR 1 h
// ahead, an INSPVAA of the next GPS week) is rejected and counted; every
// other sample is used. (It used to be taken, and the 1300 samples after it
// skipped as out of order, or sorted to the end of the log.)
TEST(InsLog, OneLineFarFromItsNeighboursCostsOnlyItself) {
  const std::int64_t t0 = midnight(2027, 1, 1);
  for (const bool novatel : {false, true}) {
    const std::string text = novatel ? inspva_log(2001, 1000.0, 700) : pashr_log(2001, 700, 3600.0);
    const std::int64_t start = novatel ? gps_to_unix_utc_ns(2200, 1000.0) : t0;
    std::istringstream in(text);
    InsLogReader reader(in, "a");
    InsStreamInterpolator interp(reader);
    std::size_t ok = 0;
    for (int j = 0; j < 1000; ++j) {
      const double t = 0.005 + 0.02 * j;
      const InsQuery q = interp.at(start + ns(t));
      if (q.status != InsLookup::ok) continue;
      ++ok;
      EXPECT_NEAR(azimuth_difference_deg(q.state.attitude.heading_deg, 10.0 * t), 0.0, 6e-3) << t;
    }
    EXPECT_EQ(ok, 1000u) << novatel;
    const InsLog& s = interp.finish();
    EXPECT_EQ(interp.attitude_samples(), 2000u);
    EXPECT_EQ(interp.last_attitude_ns(), start + ns(20.0));
    EXPECT_EQ(s.corrupt.at("time stamp far from its neighbours"), 1u);
    EXPECT_EQ(s.corrupt_total(), 1u);
    EXPECT_EQ(s.ignored.count("attitude: repeated or out-of-order time stamp"), 0u);
    // The whole-log reader: the same rule, not a sort that keeps it.
    std::istringstream whole(text);
    const InsLog log = read_ins_log(whole, "a");
    EXPECT_EQ(log.attitude.size(), 2000u);
    EXPECT_EQ(log.attitude.back().t_utc_ns, start + ns(20.0));
  }
  // The first line or the last one far off: the same.
  for (const int bad : {0, 2000}) {
    std::istringstream in(pashr_log(2001, bad, 3600.0));
    const InsLog log = read_ins_log(in, "a");
    EXPECT_EQ(log.attitude.size(), 2000u) << bad;
    EXPECT_EQ(log.corrupt.at("time stamp far from its neighbours"), 1u);
  }
}

// One line stamped a little ahead, within the tolerance (a valid $PASHR or
// INSPVAA 0.5 s ahead of its neighbours): it alone is dropped and counted.
// (It used to be taken, and the 49 samples after it skipped as out of
// order: a 0.5 s attitude gap, 26 of 19000 rows lost by
// bench/bench_corrupt_lines.sh.)
TEST(InsLog, OneLineAheadWithinTheToleranceCostsOnlyItself) {
  const std::int64_t t0 = midnight(2027, 1, 1);
  for (const bool novatel : {false, true}) {
    std::string text;
    if (novatel) {
      for (int k = 0; k < 2001; ++k)
        text += novatel_line(2200, 1000.0 + 0.01 * k + (k == 700 ? 0.5 : 0.0), 0.5, -0.25,
                             std::fmod(0.1 * (k + (k == 700 ? 50 : 0)), 360.0));
    } else {
      text = pashr_log(2001, 700, 0.5);
    }
    const std::int64_t start = novatel ? gps_to_unix_utc_ns(2200, 1000.0) : t0;
    std::istringstream in(text);
    InsLogReader reader(in, "a");
    InsStreamInterpolator interp(reader);
    std::size_t ok = 0;
    for (int j = 0; j < 1000; ++j) {
      const double t = 0.005 + 0.02 * j;
      const InsQuery q = interp.at(start + ns(t));
      if (q.status != InsLookup::ok) continue;
      ++ok;
      EXPECT_NEAR(azimuth_difference_deg(q.state.attitude.heading_deg, 10.0 * t), 0.0, 6e-3) << t;
    }
    EXPECT_EQ(ok, 1000u) << novatel;
    const InsLog& s = interp.finish();
    EXPECT_EQ(interp.attitude_samples(), 2000u) << novatel;
    EXPECT_EQ(s.corrupt.at("time stamp far from its neighbours"), 1u);
    EXPECT_EQ(s.corrupt_total(), 1u);
    EXPECT_EQ(s.ignored.count("attitude: repeated or out-of-order time stamp"), 0u);
    std::istringstream whole(text);
    EXPECT_EQ(read_ins_log(whole, "a").attitude.size(), 2000u) << novatel;
  }
  // Two samples swapped (one 10 ms ahead) are no outlier: both are read
  // (the whole-log reader sorts them), none counted.
  std::string text = nmea("GPZDA,000000.00,01,01,2027,00,00");
  for (int k = 0; k < 400; ++k) {
    const int j = k == 200 ? 201 : k == 201 ? 200 : k;
    char body[160];
    std::snprintf(body, sizeof body, "PASHR,%s,1.00,T,+0.50,-0.25,+0.00,0.010,0.010,0.050,2,1",
                  hhmmss(0.01 * j).c_str());
    text += nmea(body);
  }
  std::istringstream in(text);
  const InsLog log = read_ins_log(in, "a");
  EXPECT_EQ(log.attitude.size(), 400u);
  EXPECT_EQ(log.corrupt_total(), 0u);
}

// A run of lines sharing one wrong time (docs/logs.md): up to 5 are each
// dropped; 6 continue from each other, are taken for a gap, and the return
// behind them is refused.
TEST(InsLog, RunOfWrongTimes) {
  for (const int run : {5, 6}) {
    std::string text;
    for (int k = 0; k < 400; ++k)
      text += novatel_line(2200, 1000.0 + 0.01 * k + (k >= 200 && k < 200 + run ? 3600.0 : 0.0),
                           0, 0, 1);
    std::istringstream in(text);
    if (run == 5) {
      const InsLog log = read_ins_log(in, "a");
      EXPECT_EQ(log.attitude.size(), 395u);
      EXPECT_EQ(log.corrupt.at("time stamp far from its neighbours"), 5u);
    } else {
      EXPECT_THROW((void)read_ins_log(in, "a"), InputError);
    }
  }
}

// --- Positions far from their neighbours (docs/logs.md) --------------------
// A path in a local ENU frame (m) at t s, put on a sphere about 43.88° N,
// 125.35° E, 200 m: the test's own smooth map (no tcal code), so the
// positions it writes are a smooth path.
using Path = Eigen::Vector3d (*)(double);
GeodeticPosition on_sphere(const Eigen::Vector3d& enu) {
  constexpr double R = 6371000.0, lat0 = 43.88, lon0 = 125.35;
  return {lat0 + rad_to_deg(enu.y() / R),
          lon0 + rad_to_deg(enu.x() / (R * std::cos(deg_to_rad(lat0)))), 200.0 + enu.z()};
}
// A car at 20 m/s to the north-east.
Eigen::Vector3d road(double t) {
  return Eigen::Vector3d(14.142, 14.142, 0.0) * t;
}
// An aircraft at 300 m/s in a level 3 g turn (29.4 m/s², radius 3061 m),
// climbing at 10 m/s.
Eigen::Vector3d aircraft(double t) {
  const double v = 300.0, a = 29.4, r = v * v / a, w = v / r;
  return {r * std::sin(w * t), r * (1.0 - std::cos(w * t)), 10.0 * t};
}
// Metres between two positions (the same local sphere).
double metres(const GeodeticPosition& a, const GeodeticPosition& b) {
  constexpr double R = 6371000.0;
  const double dn = deg_to_rad(a.lat_deg - b.lat_deg) * R,
               de = deg_to_rad(a.lon_deg - b.lon_deg) * R * std::cos(deg_to_rad(a.lat_deg));
  return std::sqrt(dn * dn + de * de + (a.h_m - b.h_m) * (a.h_m - b.h_m));
}
std::string dm(double deg, int deg_digits) {
  const double a = std::abs(deg);
  const int d = static_cast<int>(a);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%0*d%09.6f", deg_digits, d, (a - d) * 60.0);
  return buf;
}
struct Fault {
  int fix = -1;          ///< which fix (-1: none)
  double shift_s = 0.0;  ///< its time stamp moved by
  double north_m = 0.0;  ///< its position moved north by
};
// $PASHR at 100 Hz and a GGA every `gga_every` samples on `path`, from
// 2027-01-01T00:00:00 for `seconds`; the faults' fixes changed (a
// well-formed sentence, checksum recomputed).
std::string nav_log(Path path, double seconds, int gga_every, std::vector<Fault> faults = {}) {
  std::string text = nmea("GPZDA,000000.00,01,01,2027,00,00");
  const int n = static_cast<int>(std::lround(seconds * 100));
  for (int k = 0; k <= n; ++k) {
    const double t = 0.01 * k;
    char body[200];
    std::snprintf(body, sizeof body, "PASHR,%s,45.00,T,+0.50,-0.25,+0.00,0.010,0.010,0.050,2,1",
                  hhmmss(t).c_str());
    text += nmea(body);
    if (k % gga_every) continue;
    double shift = 0, north = 0;
    for (const Fault& f : faults)
      if (f.fix == k / gga_every) shift = f.shift_s, north = f.north_m;
    const GeodeticPosition p = on_sphere(path(t) + Eigen::Vector3d(0, north, 0));
    std::snprintf(body, sizeof body, "GPGGA,%s,%s,N,%s,E,4,12,0.8,%.3f,M,0.0,M,,",
                  hhmmss(t + shift).c_str(), dm(p.lat_deg, 2).c_str(), dm(p.lon_deg, 3).c_str(),
                  p.h_m);
    text += nmea(body);
  }
  return text;
}
// What the stream interpolator gives at 50 Hz rows: the largest distance
// from the path, how many rows had a position, and the counts.
struct PositionRun {
  double worst_m = 0.0;
  std::size_t rows = 0, fixes = 0;
  InsLog summary;
};
PositionRun run_positions(const std::string& text, Path path, double seconds, std::int64_t t0,
                          double row_offset_s = 0.005) {
  std::istringstream in(text);
  InsLogReader reader(in, "a");
  InsStreamInterpolator interp(reader, 0.1, 1.5);
  PositionRun r;
  for (int j = 0; 0.02 * j + row_offset_s < seconds; ++j) {
    const double t = 0.02 * j + row_offset_s;
    const InsQuery q = interp.at(t0 + ns(t));
    if (q.status != InsLookup::ok || !q.state.position) continue;
    ++r.rows;
    r.worst_m = std::max(r.worst_m, metres(*q.state.position, on_sphere(path(t))));
  }
  r.summary = interp.finish();
  r.fixes = interp.position_samples();
  return r;
}
std::string counts(const InsLog& log) {
  std::string t;
  for (const auto& [k, v] : log.corrupt) t += "corrupt " + k + ": " + std::to_string(v) + "; ";
  for (const auto& [k, v] : log.ignored) t += "not used " + k + ": " + std::to_string(v) + "; ";
  return t;
}

// Issue 25 / bench/bench_corrupt_lines.sh case 6: one GGA 100 km off (a
// valid checksum, the right time) is dropped alone and counted; the rows
// around it get the path's positions. (It used to be taken: 10 rows up to
// 96.5 km off, nothing counted.) Two and four such fixes in a row, one
// 500 m off, and the first and the last fix of the log, the same.
TEST(InsLog, OnePositionFarFromItsNeighboursCostsOnlyItself) {
  const std::int64_t t0 = midnight(2027, 1, 1);
  const int n_fixes = 301;  // 30 s at 10 Hz
  // The faults, and the rows with a position (50 Hz from 0.005 s: without
  // the first or the last fix, the 5 rows beyond the others have none).
  const std::vector<std::pair<std::vector<Fault>, std::size_t>> cases = {
      {{{150, 0, 100e3}}, 1500},
      {{{150, 0, 100e3}, {151, 0, 100e3}}, 1500},
      {{{0, 0, 100e3}}, 1495},
      {{{n_fixes - 1, 0, -100e3}}, 1495},
      {{{150, 0, 500.0}}, 1500},
      {{{150, 0, 100e3}, {151, 0, 100e3}, {152, 0, 100e3}, {153, 0, 100e3}}, 1500}};
  for (const auto& [faults, rows] : cases) {
    const PositionRun r = run_positions(nav_log(road, 30.0, 10, faults), road, 30.0, t0);
    const std::string what = counts(r.summary) + " fix " + std::to_string(faults[0].fix);
    EXPECT_LT(r.worst_m, 0.01) << what;  // the rows' positions: the path's (to 6-decimal minutes)
    EXPECT_EQ(r.rows, rows) << what;
    EXPECT_EQ(r.fixes, static_cast<std::size_t>(n_fixes) - faults.size()) << what;
    EXPECT_EQ(r.summary.corrupt.at("position far from its neighbours"), faults.size()) << what;
    EXPECT_EQ(r.summary.corrupt_total(), faults.size()) << what;
  }
  // The whole-log reader: the same screen.
  std::istringstream in(nav_log(road, 30.0, 10, {{150, 0, 100e3}}));
  const InsLog log = read_ins_log(in, "a");
  EXPECT_EQ(log.position.size(), static_cast<std::size_t>(n_fixes) - 1u);
  EXPECT_EQ(log.attitude.size(), 3001u);
}

// Genuinely fast but smooth motion keeps every fix: an aircraft at 300 m/s
// in a 3 g climbing turn, with fixes at 10 Hz and at 1 Hz (300 m apart,
// twice the speed bound), the first and the last fix included; one fix
// 2 km off its path there is still dropped.
TEST(InsLog, FastSmoothMotionKeepsEveryFix) {
  const std::int64_t t0 = midnight(2027, 1, 1);
  for (const int every : {10, 100}) {
    const int n_fixes = 6000 / every + 1;  // 60 s
    const PositionRun r = run_positions(nav_log(aircraft, 60.0, every), aircraft, 60.0, t0);
    EXPECT_EQ(r.fixes, static_cast<std::size_t>(n_fixes)) << counts(r.summary);
    EXPECT_EQ(r.summary.corrupt_total(), 0u) << counts(r.summary);
    EXPECT_EQ(r.rows, 3000u);
    // Linear between fixes on a 3061 m circle: ≤ a Δt²/8 = 3.7 m at 1 Hz.
    EXPECT_LT(r.worst_m, every == 10 ? 0.05 : 3.7) << every;
    const PositionRun bad = run_positions(
        nav_log(aircraft, 60.0, every, {{n_fixes / 2, 0, 2000.0}}), aircraft, 60.0, t0);
    EXPECT_EQ(bad.fixes, static_cast<std::size_t>(n_fixes) - 1u) << counts(bad.summary);
    EXPECT_EQ(bad.summary.corrupt.at("position far from its neighbours"), 1u);
  }
}

// bench case 6c: one GGA stamped 0.5 s ahead (10 Hz GGA among 100 Hz
// $PASHR, within the 1 s tolerance) is dropped alone, as a time stamp far
// from its neighbours, by the fixes' own look-ahead; the 5 fixes after it
// are kept. (They used to be skipped as out of order, and 35 rows got
// positions interpolated towards the misplaced fix.) A pair of fixes
// swapped is no outlier.
TEST(InsLog, OneFixAheadWithinTheToleranceCostsOnlyItself) {
  const std::int64_t t0 = midnight(2027, 1, 1);
  const PositionRun r = run_positions(nav_log(road, 30.0, 10, {{150, 0.5, 0}}), road, 30.0, t0);
  EXPECT_LT(r.worst_m, 0.01) << counts(r.summary);
  EXPECT_EQ(r.rows, 1500u);
  EXPECT_EQ(r.fixes, 300u) << counts(r.summary);
  EXPECT_EQ(r.summary.corrupt.at("time stamp far from its neighbours"), 1u);
  EXPECT_EQ(r.summary.corrupt_total(), 1u);
  EXPECT_EQ(r.summary.ignored.count("position: repeated or out-of-order time stamp"), 0u)
      << counts(r.summary);
  // Fix 150 stamped as 151 and 151 as 150 (positions with their times).
  const PositionRun swapped =
      run_positions(nav_log(road, 30.0, 10, {{150, 0.1, 0}, {151, -0.1, 0}}), road, 30.0, t0);
  EXPECT_EQ(swapped.summary.corrupt_total(), 0u) << counts(swapped.summary);
}

// NovAtel INSPVAA: one record whose position is 100 km off loses its
// position only (its attitude and time are those of its neighbours).
TEST(InsLog, NovatelPositionFarFromItsNeighbours) {
  std::string text;
  for (int k = 0; k <= 3000; ++k) {
    const double t = 0.01 * k;
    const GeodeticPosition p = on_sphere(road(t) + Eigen::Vector3d(0, k == 1500 ? 100e3 : 0, 0));
    char body[400];
    std::snprintf(body, sizeof body,
                  "INSPVAA,COM1,0,31.0,FINESTEERING,2200,%.3f,02040000,5615,1541;2200,%.9f,%.9f,"
                  "%.9f,%.3f,0.1,0.2,0.0,0.5,-0.25,45.0,INS_SOLUTION_GOOD",
                  1000.0 + t, 1000.0 + t, p.lat_deg, p.lon_deg, p.h_m);
    char crc[16];
    std::snprintf(crc, sizeof crc, "*%08x", novatel::crc32(body));
    text += std::string("#") + body + crc + "\r\n";
  }
  const PositionRun r = run_positions(text, road, 30.0, gps_to_unix_utc_ns(2200, 1000.0));
  EXPECT_LT(r.worst_m, 0.01) << counts(r.summary);
  EXPECT_EQ(r.rows, 1500u);
  EXPECT_EQ(r.fixes, 3000u);
  EXPECT_EQ(r.summary.corrupt.at("position far from its neighbours"), 1u);
  std::istringstream in(text);
  const InsLog log = read_ins_log(in, "a");
  EXPECT_EQ(log.attitude.size(), 3001u);
  EXPECT_EQ(log.position.size(), 3000u);
}

// A genuine gap is not an outlier: the samples after it continue from it.
TEST(InsLog, GapIsNotAnOutlier) {
  std::string text;
  for (int k = 0; k < 300; ++k)
    text += novatel_line(2200, 1000.0 + 0.01 * k + (k >= 150 ? 60.0 : 0.0), 0, 0, 1);
  std::istringstream in(text);
  const InsLog log = read_ins_log(in, "a");
  EXPECT_EQ(log.attitude.size(), 300u);
  EXPECT_EQ(log.corrupt_total(), 0u);
}

// A log that runs backwards is refused with its line and time, instead of
// every turntable row "outside the INS log".
TEST(InsLog, ReversedLogIsRefused) {
  std::string text;
  for (int k = 399; k >= 0; --k) text += novatel_line(2200, 1000.0 + 0.013 * k, 0, 0, 1);
  std::istringstream in(text);
  try {
    (void)read_ins_log(in, "rev.log");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("not in time order"), std::string::npos) << e.what();
    // The first sample more than 1 s behind the first one: line 78 (1.001 s).
    EXPECT_EQ(e.line(), 78u) << e.what();
  }
}

// The format goes by the plurality of the first lines, and lines of the
// other format are foreign (not used), not corrupt.
TEST(InsLog, FormatByPluralityAndForeignLines) {
  std::string nm = pashr_log(50);
  nm.insert(nm.find("$PASHR"), novatel_line(2200, 1000.0, 0, 0, 1));
  std::istringstream a(nm);
  const InsLog la = read_ins_log(a, "a");
  EXPECT_EQ(la.format, InsLogFormat::nmea);
  EXPECT_EQ(la.attitude.size(), 50u);
  EXPECT_EQ(la.ignored.at("NovAtel line in an NMEA log"), 1u);
  EXPECT_EQ(la.corrupt_total(), 0u);
  std::string nv = inspva_log(50, 1000.0);
  nv = nmea("GPZDA,000000.00,01,01,2027,00,00") + nv +
       nmea("GPGGA,000000.00,4352.8000,N,12521.0000,E,4,12,0.8,200.0,M,-12.5,M,,");
  std::istringstream b(nv);
  const InsLog lb = read_ins_log(b, "b");
  EXPECT_EQ(lb.format, InsLogFormat::novatel);
  EXPECT_EQ(lb.attitude.size(), 50u);
  EXPECT_EQ(lb.ignored.at("NMEA sentence in a NovAtel log"), 2u);
  EXPECT_EQ(lb.corrupt_total(), 0u);
}

// A first query far into the log does not make the window hold the log up
// to there (it held all 6000 epochs × 2 samples).
TEST(InsLog, StreamWindowStaysBoundedForAFarQuery) {
  std::istringstream in(inspva_log(6000, 1000.0));
  InsLogReader reader(in, "a");
  InsStreamInterpolator interp(reader);  // retention 2 s + 1 s position gap
  const InsQuery q = interp.at(gps_to_unix_utc_ns(2200, 1055.005));
  EXPECT_EQ(q.status, InsLookup::ok);
  EXPECT_NEAR(q.state.attitude.heading_deg, 10.0 * 55.005 - 360.0, 1e-6);
  EXPECT_LT(interp.peak_window_samples(), 2u * 320u);
}

// Through the leap second of 2016-12-31 at 10°/s of yaw: NovAtel's GPS
// times and the turntable's UTC labels, 23:59:60.x included, meet on one
// continuous scale, so every row gets the attitude of its instant (rows in
// the leap second used to get the attitude of 1 s later, 10° off). The
// labels come from GPS − UTC = 17 s before and 18 s after the inserted
// second 23:59:60: second = 43 + seconds of week up to 18 s.
TEST(InsLog, LeapSecondThroughNovatel) {
  std::string text;
  for (int k = 0; k <= 1500; ++k) text += novatel_line(1930, 10.0 + 0.01 * k, 0, 0, 0.1 * k);
  std::istringstream in(text);
  InsLogReader reader(in, "a");
  InsStreamInterpolator interp(reader);
  int checked = 0, in_leap = 0;
  for (double sow = 12.005; sow < 24.0; sow += 0.05) {
    char label[64];
    if (sow < 18.0)
      std::snprintf(label, sizeof label, "2016-12-31T23:59:%06.3fZ", 43.0 + sow);
    else
      std::snprintf(label, sizeof label, "2017-01-01T00:00:%06.3fZ", sow - 18.0);
    in_leap += sow >= 17.0 && sow < 18.0;
    const auto t = parse_iso8601_utc(label);
    ASSERT_TRUE(t) << label;
    const InsQuery q = interp.at(*t);
    ASSERT_EQ(q.status, InsLookup::ok) << label;
    EXPECT_NEAR(q.state.attitude.heading_deg, 10.0 * (sow - 10.0), 1e-6) << label;
    EXPECT_NEAR(q.state.rate_deg_s[0], 10.0, 1e-6) << label;
    ++checked;
  }
  EXPECT_EQ(in_leap, 20);
  EXPECT_EQ(checked, 240);
}

TEST(InsLog, ReadsCsvAndCountsBadRows) {
  std::istringstream in(
      "time_utc,ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,"
      "vehicle_h_m\n"
      "2027-01-01T00:00:00.00Z,10,1,2,43.88,125.35,200\n"
      "2027-01-01T00:00:00.01Z,11,1,2,43.88,125.35,200\n"
      "2027-01-01T00:00:0x.02Z,12,1,2,43.88,125.35,200\n"
      "2027-01-01T00:00:00.03Z,abc,1,2,43.88,125.35,200\n"
      "2027-01-01T00:00:00.04Z,13,1\n");
  const InsLog log = read_ins_log(in, "ins.csv");
  EXPECT_EQ(log.format, InsLogFormat::csv);
  EXPECT_EQ(log.attitude.size(), 2u);
  EXPECT_EQ(log.position.size(), 2u);
  EXPECT_EQ(log.corrupt.at("CSV: bad time_utc"), 1u);
  EXPECT_EQ(log.corrupt.at("CSV: bad number"), 1u);
  EXPECT_EQ(log.corrupt.at("CSV: malformed row"), 1u);
  std::istringstream missing("time_utc,ins_heading_deg,ins_pitch_deg\n2027-01-01T00:00:00Z,1,2\n");
  EXPECT_THROW((void)read_ins_log(missing, "m.csv"), InputError);
}

// Closed form of the geodesic: if T_b = R(n, θ) T_a for a fixed axis n, the
// attitude at fraction f is R(n, fθ) T_a. Angle-by-angle interpolation is
// off by up to ~0.1° for these attitudes, so the test tells them apart.
TEST(InsLog, SlerpFollowsTheGeodesic) {
  std::mt19937_64 rng(test::kSeed);
  double worst = 0, worst_linear = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Attitude a = test::random_attitude(rng, 30.0);
    const Eigen::Vector3d n = Eigen::Vector3d::Random().normalized();
    const double theta = deg_to_rad(test::uniform(rng, 1.0, 20.0));
    const Eigen::Matrix3d Ta = T_n_i_from_attitude(a);
    const Eigen::Matrix3d Tb = Eigen::AngleAxisd(theta, n).toRotationMatrix() * Ta;
    const EulerRad eb = matrix_to_euler(Tb);
    const Attitude b{rad_to_deg(-eb.alpha_rad), rad_to_deg(eb.beta_rad), rad_to_deg(eb.gamma_rad)};
    const double f = test::uniform(rng, 0.0, 1.0);
    const Eigen::Matrix3d want = Eigen::AngleAxisd(f * theta, n).toRotationMatrix() * Ta;
    worst =
        std::max(worst, rotation_angle_between(T_n_i_from_attitude(slerp_attitude(a, b, f)), want));
    const Attitude lin{a.heading_deg + f * azimuth_difference_deg(b.heading_deg, a.heading_deg),
                       a.pitch_deg + f * (b.pitch_deg - a.pitch_deg),
                       a.roll_deg + f * (b.roll_deg - a.roll_deg)};
    worst_linear = std::max(worst_linear, rotation_angle_between(T_n_i_from_attitude(lin), want));
  }
  EXPECT_LT(rad_to_deg(worst), 1e-11);
  EXPECT_GT(rad_to_deg(worst_linear), 1e-3);
  // Ends: f = 0 and 1 give the samples.
  const Attitude a{359.0, 2.0, -3.0}, b{1.0, 2.5, -2.0};
  EXPECT_NEAR(slerp_attitude(a, b, 0).heading_deg, 359.0, 1e-10);
  EXPECT_NEAR(slerp_attitude(a, b, 1).heading_deg, 1.0, 1e-10);
  EXPECT_NEAR(slerp_attitude(a, b, 1).roll_deg, -2.0, 1e-10);
}

InsLog synthetic_log(double dt, int n) {
  InsLog log;
  log.source = "synthetic";
  for (int k = 0; k < n; ++k) {
    const std::int64_t t = 1'800'000'000 * kNsPerS + ns(k * dt);
    // Turning at 10°/s through north, pitching and rolling slowly.
    log.attitude.push_back(
        {t, {wrap_0_360_deg(355.0 + 10.0 * k * dt), 1.0 + 0.5 * k * dt, -2.0 - 0.25 * k * dt}});
  }
  for (int k = 0; k * 0.1 < n * dt; ++k)
    log.position.push_back(
        {1'800'000'000 * kNsPerS + ns(k * 0.1), {43.0 + 1e-5 * k, 125.0, 200.0 + 0.1 * k}});
  return log;
}

TEST(InsLog, InterpolatorRatesGapsAndPositions) {
  InsLog log = synthetic_log(0.01, 200);
  const std::int64_t t0 = 1'800'000'000 * kNsPerS;
  const InsInterpolator interp(log);
  const auto q = interp.at(t0 + ns(0.505));
  ASSERT_EQ(q.status, InsLookup::ok);
  EXPECT_NEAR(q.state.rate_deg_s[0], 10.0, 1e-9);
  EXPECT_NEAR(q.state.rate_deg_s[1], 0.5, 1e-9);
  EXPECT_NEAR(q.state.rate_deg_s[2], -0.25, 1e-9);
  // SLERP of a turn with tilt: within 1e-5° of the angle-wise value here.
  EXPECT_NEAR(q.state.attitude.heading_deg, 0.05, 1e-5);  // 360.05 wrapped
  ASSERT_TRUE(q.state.position);
  EXPECT_NEAR(q.state.position->lat_deg, 43.0 + 5.05e-5, 1e-10);
  EXPECT_NEAR(q.state.position->h_m, 200.505, 1e-6);
  // At a sample time: the sample.
  EXPECT_NEAR(interp.at(t0 + ns(0.5)).state.attitude.pitch_deg, 1.25, 1e-9);
  EXPECT_EQ(interp.at(t0 - ns(0.001)).status, InsLookup::outside);
  EXPECT_EQ(interp.at(t0 + ns(2.5)).status, InsLookup::outside);
  // Remove 0.12 s of attitude: a gap beyond 0.1 s.
  log.attitude.erase(log.attitude.begin() + 100, log.attitude.begin() + 111);
  const InsInterpolator gappy(log);
  EXPECT_EQ(gappy.at(t0 + ns(1.05)).status, InsLookup::attitude_gap);
  EXPECT_EQ(gappy.at(t0 + ns(0.985)).status, InsLookup::ok);
  const InsInterpolator wide(log, 0.2);
  EXPECT_EQ(wide.at(t0 + ns(1.05)).status, InsLookup::ok);
  // Positions 1.2 s apart: a position gap.
  log.position.erase(log.position.begin() + 5, log.position.begin() + 16);
  const InsInterpolator pgap(log, 0.2);
  EXPECT_EQ(pgap.at(t0 + ns(1.05)).status, InsLookup::position_gap);
}

// Quantized angles (NMEA $PASHR's 0.01°): adjacent-sample rates carry up to
// 0.01°/Δt of error, a window of w up to 0.01°/w; exact data stays exact.
TEST(InsLog, RateWindow) {
  InsLog log;
  const std::int64_t t0 = 1'800'000'000 * kNsPerS;
  for (int k = 0; k < 300; ++k) {
    const double h = 7.0 * k * 0.01 + 0.3 * std::sin(k * 0.01);
    log.attitude.push_back({t0 + ns(k * 0.01), {std::round(h * 100) / 100, 0.0, 0.0}});
  }
  const InsInterpolator adjacent(log), windowed(log, 0.1, 1.0, 0.1);
  double worst_adjacent = 0, worst_windowed = 0;
  for (int j = 20; j < 280; ++j) {
    const double t = j * 0.01 + 0.0037;
    const double truth = 7.0 + 0.3 * std::cos(t);
    worst_adjacent =
        std::max(worst_adjacent, std::abs(adjacent.at(t0 + ns(t)).state.rate_deg_s[0] - truth));
    worst_windowed =
        std::max(worst_windowed, std::abs(windowed.at(t0 + ns(t)).state.rate_deg_s[0] - truth));
  }
  EXPECT_GT(worst_adjacent, 0.3);  // quantization shows
  EXPECT_LT(worst_adjacent, 1.0 + 0.01);
  EXPECT_LT(worst_windowed, 0.1 + 0.01);
  // Exact samples of a constant rate: exact rates with or without a window,
  // and a window stops at a gap instead of differencing across it.
  InsLog lin;
  for (int k = 0; k < 100; ++k)
    if (k < 50 || k > 60) lin.attitude.push_back({t0 + ns(k * 0.01), {5.0 * k * 0.01, 0.0, 0.0}});
  const InsInterpolator w(lin, 0.1, 1.0, 0.2);
  EXPECT_NEAR(w.at(t0 + ns(0.305)).state.rate_deg_s[0], 5.0, 1e-9);
  EXPECT_NEAR(w.at(t0 + ns(0.485)).state.rate_deg_s[0], 5.0, 1e-9);
  EXPECT_EQ(w.at(t0 + ns(0.55)).status, InsLookup::attitude_gap);
}

TEST(InsLog, StreamedInterpolationEqualsTheWholeLogs) {
  // The streaming window (constant memory) against the log read whole, on
  // simulated drive logs with lost, corrupt and truncated lines, an outage,
  // both formats, rates over a window, and turntable times that step back
  // by up to a second: the same states, bit for bit.
  for (const InsLogFormat format : {InsLogFormat::nmea, InsLogFormat::novatel}) {
    DriveLogConfig c;
    c.format = format;
    c.duration_s = 60;
    c.sensor_noise = true;
    std::stringstream ins, tt;
    std::vector<DriveTruthRow> truth;
    write_drive_logs(c, Eigen::Matrix3d::Identity(), ins, tt, &truth);
    const std::string text = ins.str();
    std::istringstream whole_in(text), stream_in(text);
    const InsLog whole = read_ins_log(whole_in, "a");
    const InsInterpolator ref(whole, 0.1, 1.0, 0.1);
    InsLogReader reader(stream_in, "a");
    InsStreamInterpolator streamed(reader, 0.1, 1.0, 0.1);
    std::mt19937_64 rng(test::kSeed);
    std::size_t compared = 0, ok = 0;
    for (std::size_t k = 0; k < truth.size(); ++k) {
      std::int64_t t = truth[k].t_utc_ns;
      if (k % 97 == 0) t -= static_cast<std::int64_t>(test::uniform(rng, 0, 1e9));  // back in time
      ASSERT_TRUE(streamed.can_query(t));
      const InsQuery a = ref.at(t), b = streamed.at(t);
      ASSERT_EQ(a.status, b.status) << "row " << k;
      ++compared;
      if (a.status != InsLookup::ok) continue;
      ++ok;
      EXPECT_EQ(a.state.attitude.heading_deg, b.state.attitude.heading_deg);
      EXPECT_EQ(a.state.attitude.pitch_deg, b.state.attitude.pitch_deg);
      EXPECT_EQ(a.state.rate_deg_s, b.state.rate_deg_s);
      ASSERT_TRUE(b.state.position);
      EXPECT_EQ(a.state.position->lat_deg, b.state.position->lat_deg);
    }
    EXPECT_GT(ok, compared * 9 / 10);
    const InsLog& s = streamed.finish();
    EXPECT_EQ(streamed.attitude_samples(), whole.attitude.size());
    EXPECT_EQ(streamed.position_samples(), whole.position.size());
    EXPECT_EQ(s.corrupt, whole.corrupt);
    EXPECT_EQ(s.lines, whole.lines);
    EXPECT_EQ(streamed.first_attitude_ns(), whole.attitude.front().t_utc_ns);
    EXPECT_EQ(streamed.last_attitude_ns(), whole.attitude.back().t_utc_ns);
    // Further back than the retention is refused, not answered wrongly.
    EXPECT_FALSE(streamed.can_query(truth.back().t_utc_ns - 3'000'000'000LL));
  }
}

}  // namespace
}  // namespace tcal
