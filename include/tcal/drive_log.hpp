#pragma once
/// @file drive_log.hpp
/// Raw logs of a simulated drive, as a vehicle writes them (SPEC 5.1): the
/// INS log (NMEA 0183 or NovAtel OEM ASCII) on the INS clock and the
/// turntable log on the turntable clock, with a latency between the two,
/// dropped and corrupt lines, lock losses and tracker offsets — so that
/// `tcal sightings` can be measured against a known truth.
///
/// Conventions: SPEC section 1 frames and angles (degrees at the
/// interface); times UTC nanoseconds since 1970 (utc_time.hpp). The latency
/// is INS time − turntable time of the same instant: an INS sample of the
/// true instant τ is stamped τ + latency, a turntable sample of τ is stamped
/// τ, so the attitude at turntable time t is the INS attitude at
/// t + latency (SPEC 5.1). The turntable is ideal (encoders read the LOS in
/// t exactly); the target is a WGS84 position; the vehicle drives north at
/// constant speed while yawing, pitching and rolling sinusoidally.
#include <Eigen/Core>
#include <cstdint>
#include <iosfwd>
#include <vector>

#include "tcal/direction.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/ins_log.hpp"
#include "tcal/noise_model.hpp"
#include "tcal/rotation.hpp"

namespace tcal {

struct DriveLogConfig {
  InsLogFormat format = InsLogFormat::nmea;  ///< nmea or novatel
  std::int64_t start_utc_ns = 0;             ///< 0: 2026-12-31T23:59:00Z (crosses midnight)
  double duration_s = 120.0;
  double ins_rate_hz = 100.0, position_rate_hz = 10.0, turntable_rate_hz = 50.0;
  double turntable_phase_s = 0.0037;  ///< turntable samples fall between INS samples
  double latency_s = 0.02;
  double yaw_rate_amplitude_deg_s = 10.0, yaw_period_s = 40.0;
  double pitch_amplitude_deg = 3.0, pitch_period_s = 23.0;
  double roll_amplitude_deg = 4.0, roll_period_s = 31.0;
  double speed_m_s = 5.0;
  GeodeticPosition start{43.88, 125.35, 220.0};
  GeodeticPosition target{44.05, 125.52, 420.0};  ///< ≈ 23 km away
  double tracker_offset_max_deg = 0.2;
  double ins_drop_fraction = 0.01;       ///< INS lines lost (single lines)
  double ins_corrupt_fraction = 0.005;   ///< INS lines with one byte changed
  double ins_truncate_fraction = 0.002;  ///< INS lines cut short
  double tt_corrupt_fraction = 0.005;    ///< turntable rows cut short
  double lock_loss_period_s = 20.0, lock_loss_duration_s = 1.0;
  double ins_outage_at_s = 50.0, ins_outage_s = 0.5;  ///< one outage longer than --max-gap
  int nmea_angle_decimals = 2;  ///< $PASHR writes HHH.HH (NovAtel); more for tests
  /// Sensor errors, off by default (the parsers are tested on exact
  /// values): the INS attitude (heading, pitch, roll 1σ of `noise`) and the
  /// tracker's reported offset (tracking 1σ) as Gauss–Markov processes
  /// (gauss_markov.hpp; an INS attitude error drifts over seconds, its
  /// sample-to-sample steps are what the rates from the log see), white
  /// encoder noise, and the
  /// target position off by `noise.position_m` per axis for the whole drive
  /// (a survey error). Drawn from their own generator (seed + 1), so the
  /// dropped and corrupt lines are the same with and without.
  bool sensor_noise = false;
  NoiseModel noise;
  double ins_noise_correlation_s = 5.0, tracker_noise_correlation_s = 0.5;
  unsigned seed = 1;
};

/// The truth of one turntable row.
struct DriveTruthRow {
  std::int64_t t_utc_ns = 0;  ///< turntable stamp = true instant
  Attitude attitude;          ///< true INS attitude at that instant (before INS errors)
  GeodeticPosition vehicle;
  AzElDeg target_n;  ///< true geographic angles of the target
  AzElDeg target_t;  ///< true target direction in t (the corrected LOS)
  AzElDeg encoder;   ///< encoder reading as logged (LOS, off the target)
  double tracker_x_deg = 0.0, tracker_y_deg = 0.0;  ///< as logged (with the tracker's error)
  bool locked = true;
  bool corrupt = false;  ///< the row was written cut short
};

struct DriveLogCounts {
  std::size_t ins_lines = 0, ins_dropped = 0, ins_corrupt = 0, ins_outage = 0;
  std::size_t tt_rows = 0, tt_corrupt = 0, tt_unlocked = 0;
};

/// The true attitude of the drive at `t_s` seconds after the start.
Attitude drive_attitude(const DriveLogConfig& c, double t_s);

/// Writes the INS log to `ins` and the turntable log (CSV: time_utc,
/// encoder_az_deg, encoder_el_deg, tracker_x_deg, tracker_y_deg, locked,
/// target_lat_deg, target_lon_deg, target_h_m) to `turntable`, for the
/// mounting `T_i_t`. Fills `truth` (one entry per turntable row) when given.
DriveLogCounts write_drive_logs(const DriveLogConfig& c, const Eigen::Matrix3d& T_i_t,
                                std::ostream& ins, std::ostream& turntable,
                                std::vector<DriveTruthRow>* truth = nullptr);

}  // namespace tcal
