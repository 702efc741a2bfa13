#include "tcal/drive_log.hpp"

#include <cmath>
#include <cstdio>
#include <ostream>
#include <random>
#include <string>

#include "tcal/angle.hpp"
#include "tcal/gauss_markov.hpp"
#include "tcal/nmea.hpp"
#include "tcal/novatel.hpp"
#include "tcal/turntable_log.hpp"
#include "tcal/utc_time.hpp"

namespace tcal {

namespace {

constexpr double kTwoPi = 2.0 * kPi;

std::int64_t start_ns(const DriveLogConfig& c) {
  return c.start_utc_ns != 0 ? c.start_utc_ns
                             : (days_from_civil(2026, 12, 31) * 86400 + 86340) * kNsPerS;
}

GeodeticPosition vehicle_at(const DriveLogConfig& c, double t_s) {
  // North at constant speed; 111 km per degree of latitude is close enough
  // for a simulated track (the truth is whatever this returns).
  return {c.start.lat_deg + c.speed_m_s * t_s / 111'132.0, c.start.lon_deg, c.start.h_m};
}

std::string time_of_day(std::int64_t ns, int decimals) {
  std::string iso = format_iso8601_utc(ns, decimals);  // YYYY-MM-DDThh:mm:ss.fffZ
  return iso.substr(11, 2) + iso.substr(14, 2) +
         iso.substr(17, 2 + (decimals > 0 ? 1 + decimals : 0));
}

std::string nmea_frame(const std::string& body) {
  char buf[8];
  std::snprintf(buf, sizeof buf, "*%02X", nmea::checksum(body));
  return "$" + body + buf;
}

std::string novatel_frame(const std::string& body) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "*%08x", novatel::crc32(body));
  return "#" + body + buf;
}

std::string dm(double deg, int deg_digits, char pos, char neg) {
  const double a = std::abs(deg);
  const int d = static_cast<int>(a);
  char buf[32];
  std::snprintf(buf, sizeof buf, "%0*d%09.6f,%c", deg_digits, d, (a - d) * 60.0,
                deg < 0 ? neg : pos);
  return buf;
}

// The encoder reading (A, E) whose LOS frame puts the target at tracker
// offset (x, y): fixed-point iteration on correct_for_tracker, whose
// Jacobian is close to the identity for offsets of a fraction of a degree.
AzElDeg encoder_for(const AzElDeg& target_t, double x, double y) {
  AzElDeg e = target_t;
  for (int k = 0; k < 30; ++k) {
    const AzElDeg got = correct_for_tracker(e, x, y);
    e.az_deg = wrap_0_360_deg(e.az_deg + azimuth_difference_deg(target_t.az_deg, got.az_deg));
    e.el_deg += target_t.el_deg - got.el_deg;
  }
  return e;
}

}  // namespace

Attitude drive_attitude(const DriveLogConfig& c, double t) {
  const double P = c.yaw_period_s;
  // Heading: the integral of a yaw rate A sin(2πt/P).
  const double h =
      30.0 + c.yaw_rate_amplitude_deg_s * P / kTwoPi * (1.0 - std::cos(kTwoPi * t / P));
  return {wrap_0_360_deg(h), c.pitch_amplitude_deg * std::sin(kTwoPi * t / c.pitch_period_s),
          c.roll_amplitude_deg * std::sin(kTwoPi * t / c.roll_period_s + 1.0)};
}

DriveLogCounts write_drive_logs(const DriveLogConfig& c, const Eigen::Matrix3d& T_i_t,
                                std::ostream& ins, std::ostream& tt,
                                std::vector<DriveTruthRow>* truth) {
  std::mt19937_64 rng(c.seed);
  std::mt19937_64 noise_rng(c.seed + 1);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  std::normal_distribution<double> g(0.0, 1.0);
  GaussMarkov<3> ins_error(c.ins_noise_correlation_s, 1.0 / c.ins_rate_hz);
  GaussMarkov<2> tracker_error(c.tracker_noise_correlation_s, 1.0 / c.turntable_rate_hz);
  DriveLogCounts n;
  const std::int64_t t0 = start_ns(c);
  const std::int64_t latency_ns = std::llround(c.latency_s * 1e9);
  constexpr double kGeoid = -12.5;  // geoid above the ellipsoid, m (GGA field 11)

  auto emit_ins = [&](std::string line) {
    ++n.ins_lines;
    const double r = U(rng);
    if (r < c.ins_drop_fraction) {
      ++n.ins_dropped;
      return;
    }
    if (r < c.ins_drop_fraction + c.ins_corrupt_fraction) {
      // One digit changed: the checksum or CRC no longer matches.
      const std::size_t at = line.size() / 3 + static_cast<std::size_t>(U(rng) * line.size() / 3);
      for (std::size_t k = at; k < line.size(); ++k)
        if (line[k] >= '0' && line[k] <= '9') {
          line[k] = line[k] == '9' ? '0' : static_cast<char>(line[k] + 1);
          break;
        }
      ++n.ins_corrupt;
    } else if (r < c.ins_drop_fraction + c.ins_corrupt_fraction + c.ins_truncate_fraction) {
      line.resize(line.size() / 2);
      ++n.ins_corrupt;
    }
    ins << line << "\r\n";
  };

  const auto n_ins = static_cast<long long>(std::floor(c.duration_s * c.ins_rate_hz));
  const long long pos_every = std::max(1LL, std::llround(c.ins_rate_hz / c.position_rate_hz));
  const long long zda_every = std::max(1LL, std::llround(c.ins_rate_hz));
  for (long long k = 0; k <= n_ins; ++k) {
    const double t = static_cast<double>(k) / c.ins_rate_hz;
    if (t >= c.ins_outage_at_s && t < c.ins_outage_at_s + c.ins_outage_s) {
      ++n.ins_outage;
      continue;
    }
    const std::int64_t stamp = t0 + std::llround(t * 1e9) + latency_ns;
    Attitude a = drive_attitude(c, t);
    if (c.sensor_noise) {
      const auto& e = ins_error.next(noise_rng);
      a = {wrap_0_360_deg(a.heading_deg + c.noise.heading_deg * e[0]),
           a.pitch_deg + c.noise.pitch_deg * e[1], a.roll_deg + c.noise.roll_deg * e[2]};
    }
    const GeodeticPosition p = vehicle_at(c, t);
    char body[512];
    if (c.format == InsLogFormat::novatel) {
      const std::int64_t since_epoch = gps_ns_since_gps_epoch(stamp);
      const long long week = since_epoch / (604800 * kNsPerS);
      const double sow = static_cast<double>(since_epoch - week * 604800 * kNsPerS) * 1e-9;
      std::snprintf(body, sizeof body,
                    "INSPVAA,COM1,0,45.0,FINESTEERING,%lld,%.3f,02000020,18bc,16809;%lld,%.9f,"
                    "%.11f,%.11f,%.4f,%.4f,%.4f,%.4f,%.9f,%.9f,%.9f,INS_SOLUTION_GOOD",
                    week, sow, week, sow, p.lat_deg, p.lon_deg, p.h_m, c.speed_m_s, 0.0, 0.0,
                    a.roll_deg, a.pitch_deg, a.heading_deg);
      emit_ins(novatel_frame(body));
      continue;
    }
    const std::string tod = time_of_day(stamp, 3);
    if (k % zda_every == 0) {
      const std::string iso = format_iso8601_utc(stamp, 3);
      std::snprintf(body, sizeof body, "GPZDA,%s,%s,%s,%s,00,00", tod.c_str(),
                    iso.substr(8, 2).c_str(), iso.substr(5, 2).c_str(), iso.substr(0, 4).c_str());
      emit_ins(nmea_frame(body));
    }
    const int d = c.nmea_angle_decimals;
    std::snprintf(body, sizeof body, "PASHR,%s,%.*f,T,%+.*f,%+.*f,+0.00,0.010,0.010,0.050,2,1",
                  tod.c_str(), d, a.heading_deg, d, a.roll_deg, d, a.pitch_deg);
    emit_ins(nmea_frame(body));
    if (k % pos_every == 0) {
      std::snprintf(body, sizeof body, "GPGGA,%s,%s,%s,4,14,0.7,%.3f,M,%.3f,M,,", tod.c_str(),
                    dm(p.lat_deg, 2, 'N', 'S').c_str(), dm(p.lon_deg, 3, 'E', 'W').c_str(),
                    p.h_m - kGeoid, kGeoid);
      emit_ins(nmea_frame(body));
    }
  }

  tt << "time_utc,encoder_az_deg,encoder_el_deg,tracker_x_deg,tracker_y_deg,locked,"
        "target_lat_deg,target_lon_deg,target_h_m\n";
  char tgt[96];
  GeodeticPosition surveyed = c.target;
  if (c.sensor_noise) {
    const double e = c.noise.position_m * g(noise_rng), nn = c.noise.position_m * g(noise_rng),
                 u = c.noise.position_m * g(noise_rng);
    const double m_per_deg = 111320.0;  // a metre-level survey error: the spherical scale is enough
    surveyed.lat_deg += nn / m_per_deg;
    surveyed.lon_deg += e / (m_per_deg * std::cos(deg_to_rad(c.target.lat_deg)));
    surveyed.h_m += u;
  }
  std::snprintf(tgt, sizeof tgt, "%.10f,%.10f,%.4f", surveyed.lat_deg, surveyed.lon_deg,
                surveyed.h_m);
  const auto n_tt = static_cast<long long>(
      std::floor((c.duration_s - c.turntable_phase_s) * c.turntable_rate_hz));
  for (long long j = 0; j <= n_tt; ++j) {
    const double t = c.turntable_phase_s + static_cast<double>(j) / c.turntable_rate_hz;
    DriveTruthRow row;
    row.t_utc_ns = t0 + std::llround(t * 1e9);
    row.attitude = drive_attitude(c, t);
    row.vehicle = vehicle_at(c, t);
    row.target_n = target_angles(row.vehicle, c.target).azel();
    const Eigen::Vector3d v_t =
        T_i_t * T_n_i_from_attitude(row.attitude) * direction_from_azel(row.target_n);
    row.target_t = azel_from_direction(v_t);
    row.locked = std::fmod(t, c.lock_loss_period_s) >= c.lock_loss_duration_s;
    // The tracker holds the target near the boresight, wandering slowly.
    row.tracker_x_deg = c.tracker_offset_max_deg * std::sin(t / 3.1);
    row.tracker_y_deg = c.tracker_offset_max_deg * std::cos(t / 4.3);
    row.encoder = encoder_for(row.target_t, row.tracker_x_deg, row.tracker_y_deg);
    if (c.sensor_noise) {
      const auto& e = tracker_error.next(noise_rng);
      row.tracker_x_deg += c.noise.tracking_deg * e[0];
      row.tracker_y_deg += c.noise.tracking_deg * e[1];
      row.encoder.az_deg = wrap_0_360_deg(row.encoder.az_deg + c.noise.encoder_deg * g(noise_rng));
      row.encoder.el_deg += c.noise.encoder_deg * g(noise_rng);
    }
    char line[512];
    if (row.locked)
      std::snprintf(line, sizeof line, "%s,%.9f,%.9f,%.6f,%.6f,1,%s",
                    format_iso8601_utc(row.t_utc_ns, 6).c_str(), row.encoder.az_deg,
                    row.encoder.el_deg, row.tracker_x_deg, row.tracker_y_deg, tgt);
    else
      std::snprintf(line, sizeof line, "%s,%.9f,%.9f,,,0,%s",
                    format_iso8601_utc(row.t_utc_ns, 6).c_str(), row.encoder.az_deg,
                    row.encoder.el_deg, tgt);
    std::string s(line);
    ++n.tt_rows;
    n.tt_unlocked += !row.locked;
    if (U(rng) < c.tt_corrupt_fraction) {
      s.resize(s.size() / 2);
      row.corrupt = true;
      ++n.tt_corrupt;
    }
    tt << s << "\n";
    if (truth) truth->push_back(row);
  }
  return n;
}

}  // namespace tcal
