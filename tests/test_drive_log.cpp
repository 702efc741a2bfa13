// Simulated drive logs through `tcal sightings`, against the truth
// (drive_log.hpp, SPEC 5.1).
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "tcal/angle.hpp"
#include "tcal/calibration.hpp"
#include "tcal/drive_log.hpp"
#include "tcal/ins_log.hpp"
#include "tcal/pointing.hpp"
#include "tcal/sightings.hpp"
#include "tcal/utc_time.hpp"

namespace tcal {
namespace {

namespace fs = std::filesystem;

double attitude_error_deg(const Attitude& a, const Attitude& b) {
  return rad_to_deg(rotation_angle_between(T_n_i_from_attitude(a), T_n_i_from_attitude(b)));
}

struct Errors {
  std::size_t written = 0, matched = 0;
  double att_shifted = 0;  ///< sighting attitude vs truth at t − latency (interpolation)
  double att_latency = 0;  ///< attitude_at(s, latency) vs truth at t
  double encoder = 0;      ///< corrected LOS vs the true target direction in t
  double pointing = 0;     ///< display with latency vs the true target angles
  double pointing_no_latency = 0;
  double rate = 0;  ///< heading rate vs truth, deg/s
};

Errors run_pipeline(const DriveLogConfig& c, const std::string& name,
                    const std::string& extra = "") {
  const fs::path dir =
      fs::temp_directory_path() / ("tcal_drive_" + name + std::to_string(::getpid()));
  fs::create_directories(dir);
  const Eigen::Matrix3d T_i_t =
      euler_to_matrix({deg_to_rad(1.2), deg_to_rad(-0.7), deg_to_rad(0.4)});
  std::vector<DriveTruthRow> truth;
  DriveLogCounts counts;
  {
    std::ofstream ins(dir / "ins.log", std::ios::binary), tt(dir / "tt.csv", std::ios::binary);
    counts = write_drive_logs(c, T_i_t, ins, tt, &truth);
  }
  // Every corrupted INS line is detected as corrupt, none else.
  const InsLog log = read_ins_log((dir / "ins.log").string());
  EXPECT_EQ(log.corrupt_total(), counts.ins_corrupt);
  const std::string cmd = std::string(TCAL_CLI) + " sightings --ins " + (dir / "ins.log").string() +
                          " --turntable " + (dir / "tt.csv").string() + " -o " +
                          (dir / "s.csv").string() + " " + extra + " 2> " +
                          (dir / "err.txt").string();
  EXPECT_EQ(std::system(cmd.c_str()), 0) << cmd;
  std::ifstream in(dir / "s.csv", std::ios::binary);
  CsvReader reader(in, "s.csv");
  SightingParser parser(reader, {true, true, 0.0});
  const std::size_t tcol = *reader.find("time_utc");
  std::map<std::int64_t, const DriveTruthRow*> by_time;
  for (const auto& r : truth) by_time[r.t_utc_ns] = &r;
  Calibration cal;
  cal.T_i_t = T_i_t;
  Errors e;
  CsvRow row;
  while (reader.next(row)) {
    ++e.written;
    const Sighting s = parser.parse(row);
    const auto it = by_time.find(*parse_iso8601_utc(row.fields[tcol]));
    if (it == by_time.end()) continue;
    ++e.matched;
    const DriveTruthRow& t = *it->second;
    EXPECT_TRUE(t.locked && !t.corrupt);
    const double tau =
        ns_to_s(t.t_utc_ns - (c.start_utc_ns != 0 ? c.start_utc_ns
                                                  : by_time.begin()->first -
                                                        std::llround(c.turntable_phase_s * 1e9)));
    e.att_shifted = std::max(e.att_shifted,
                             attitude_error_deg(s.attitude, drive_attitude(c, tau - c.latency_s)));
    e.att_latency =
        std::max(e.att_latency, attitude_error_deg(attitude_at(s, c.latency_s), t.attitude));
    e.encoder = std::max(e.encoder, angle_between_deg(direction_from_azel(*s.encoder),
                                                      direction_from_azel(t.target_t)));
    const double yaw_rate =
        c.yaw_rate_amplitude_deg_s * std::sin(2 * kPi * (tau - c.latency_s) / c.yaw_period_s);
    e.rate = std::max(e.rate, std::abs((*s.ins_rate_deg_s)[0] - yaw_rate));
    const AzElDeg shown = display(cal, attitude_at(s, c.latency_s), *s.encoder);
    e.pointing = std::max(
        e.pointing, angle_between_deg(direction_from_azel(shown), direction_from_azel(t.target_n)));
    const AzElDeg shown0 = display(cal, s.attitude, *s.encoder);
    e.pointing_no_latency =
        std::max(e.pointing_no_latency,
                 angle_between_deg(direction_from_azel(shown0), direction_from_azel(t.target_n)));
  }
  // Rows written: locked, readable, not in a gap; the outage and the first
  // rows (before the first INS sample) are dropped.
  std::size_t usable = 0;
  for (const auto& r : truth) usable += r.locked && !r.corrupt;
  EXPECT_LT(e.written, usable);
  EXPECT_GT(e.written,
            usable - static_cast<std::size_t>(c.ins_outage_s * c.turntable_rate_hz) - 10);
  EXPECT_EQ(e.matched, e.written);
  std::ifstream err(dir / "err.txt");
  const std::string summary((std::istreambuf_iterator<char>(err)),
                            std::istreambuf_iterator<char>());
  EXPECT_NE(summary.find(std::to_string(counts.tt_rows) + " rows read"), std::string::npos)
      << summary;
  EXPECT_NE(summary.find(std::to_string(counts.tt_corrupt) + " malformed row"), std::string::npos)
      << summary;
  std::printf(
      "[%s] %zu of %zu rows written; max errors: attitude vs truth(t - L) %.2e deg, "
      "attitude_at(L) vs truth %.2e deg, LOS %.2e deg, heading rate %.2e deg/s, "
      "pointing %.2e deg (latency ignored: %.3f deg)\n",
      name.c_str(), e.written, counts.tt_rows, e.att_shifted, e.att_latency, e.encoder, e.rate,
      e.pointing, e.pointing_no_latency);
  fs::remove_all(dir);
  return e;
}

// NovAtel logs carry 9 decimals: the sightings agree with the truth to the
// interpolation error (|ω̇| Δt²/8 ≈ 2e-5° at 1.6°/s² and 10 ms), the
// latency correction to its first-order error (½ |ω̇| L² + rate error × L
// ≈ 5e-4° at 20 ms), the tracker correction exactly.
TEST(DriveLog, NovatelDriveThroughSightings) {
  DriveLogConfig c;
  c.format = InsLogFormat::novatel;
  const Errors e = run_pipeline(c, "novatel");
  EXPECT_LT(e.att_shifted, 1e-4);
  EXPECT_LT(e.att_latency, 1e-3);
  // The turntable log writes tracker offsets to 1e-6°: the LOS to ≤ 7.1e-7°.
  EXPECT_LT(e.encoder, 1e-6);
  EXPECT_LT(e.rate, 0.01);
  EXPECT_LT(e.pointing, 1.5e-3);
  // Ignoring 20 ms of latency at up to 10°/s of yaw costs ~0.2°.
  EXPECT_GT(e.pointing_no_latency, 0.1);
}

// NMEA $PASHR writes angles to 0.01° (NovAtel's HHH.HH): the sightings agree
// with the truth to that quantization (≤ 0.005° per angle, ≤ 0.0087° as a
// rotation). Rates from the bracketing samples 10 ms apart then carry up to
// 0.01° / 10 ms = 1°/s of quantization error, which the latency correction
// multiplies by L: ≤ 0.02° at 20 ms on top of the 0.0087°.
TEST(DriveLog, NmeaDriveThroughSightings) {
  DriveLogConfig c;
  c.format = InsLogFormat::nmea;
  const Errors e = run_pipeline(c, "nmea");
  EXPECT_LT(e.att_shifted, 0.009);
  EXPECT_LT(e.rate, 1.0 + 0.01);
  EXPECT_LT(e.att_latency, 0.0087 + 0.02 + 1e-3);
  EXPECT_LT(e.encoder, 1e-6);
  EXPECT_LT(e.pointing, 0.0087 + 0.02 + 1.5e-3);
  EXPECT_GT(e.pointing_no_latency, 0.1);
  // Rates over 0.1 s: ≤ 0.01° / 0.1 s = 0.1°/s of quantization error, up to
  // twice that where the window stops at the outage's edge.
  const Errors w = run_pipeline(c, "nmea_window", "--rate-window 0.1");
  EXPECT_LT(w.rate, 0.2 + 0.01);
  EXPECT_LT(w.att_latency, 0.0087 + 0.002 + 1e-3);
  // With more decimals the NMEA path is as accurate as NovAtel's.
  c.nmea_angle_decimals = 6;
  const Errors f = run_pipeline(c, "nmea6");
  EXPECT_LT(f.att_shifted, 1e-4);
  EXPECT_LT(f.pointing, 1.5e-3);
}

}  // namespace
}  // namespace tcal
