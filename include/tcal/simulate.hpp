#pragma once
/// @file simulate.hpp
/// Simulated sightings from a known truth: the reference against which the
/// calibration methods are tested and benchmarked.
///
/// Conventions as in pointing.hpp. Noise draws are Gaussian with the 1σ of
/// a NoiseModel; the tracker error displaces the true LOS by a random
/// tangent vector, the encoders read the mount model's exact inverse of the
/// displaced LOS plus their own noise.

#include <random>
#include <string>
#include <vector>

#include "tcal/calibration.hpp"
#include "tcal/noise_model.hpp"
#include "tcal/sightings.hpp"

namespace tcal {

/// One true sighting situation: the INS attitude and the target direction.
struct TruePose {
  Attitude attitude;
  AzElDeg target_n;
};

/// A noisy sighting of `pose` by a system whose truth is `truth` (its T_i_t
/// and mount terms). The returned Sighting holds the *measured* values.
Sighting simulate_sighting(const Calibration& truth, const TruePose& pose, const NoiseModel& noise,
                           std::mt19937_64& rng, const std::string& id);

/// Poses of the paper's field set-up: one target near the horizon at
/// `target_az_deg`, the vehicle turning through headings and tilting by up
/// to `tilt_deg` between sightings (or, with `targets` > 1, several targets
/// spread in azimuth and in elevation up to `max_el_deg`).
std::vector<TruePose> field_poses(std::mt19937_64& rng, int count, double target_az_deg,
                                  double tilt_deg, int targets = 1, double max_el_deg = 0.5);

/// A continuous track (SPEC 5.1): the vehicle yaws, pitches and rolls
/// sinusoidally while the tracker holds distant targets, and the turntable
/// is sampled at `rate_hz`. Each sighting is stamped with the turntable's
/// instant t; its attitude is the INS's sample stamped t, i.e. the true
/// attitude at t − `latency_s` (SPEC 5.1: attitude_at(s, latency) ≈ the
/// attitude at t), with the INS rates of that sample.
struct TrackConfig {
  double duration_s = 120.0, rate_hz = 50.0, latency_s = 0.03;
  std::int64_t start_utc_ns = 1'798'761'540'000'000'000;  ///< 2026-12-31T23:59:00Z
  double start_heading_deg = 30.0;
  double yaw_rate_amplitude_deg_s = 10.0, yaw_period_s = 40.0;
  double pitch_amplitude_deg = 3.0, pitch_period_s = 23.0;
  double roll_amplitude_deg = 4.0, roll_period_s = 31.0;
  /// Targets in frame n at the vehicle; the tracker moves to the next one
  /// every `segment_s` (a road that passes several landmarks).
  std::vector<AzElDeg> targets{{10.0, 0.5}, {100.0, 12.0}, {220.0, 4.0}};
  double segment_s = 10.0;
  /// Every error source of the noise model is a first-order Gauss–Markov
  /// process with this correlation time (0: white): tracker, INS and target
  /// errors are not white at 50–100 Hz. INS rates get white noise of
  /// `rate_noise_deg_s`.
  double correlation_time_s = 0.5;
  double rate_noise_deg_s = 0.01;
  NoiseModel noise;
};

/// The true attitude of a track at `t_s` seconds from its start, and its
/// rates (deg/s).
Attitude track_attitude(const TrackConfig& c, double t_s, Eigen::Vector3d* rate_deg_s = nullptr);

/// The sightings of a track, measured by a system whose truth is `truth`;
/// `poses` (if given) receives the true attitude and target of each at the
/// turntable's instant. Sighting ids are the sample numbers from 1.
std::vector<Sighting> simulate_track(const Calibration& truth, const TrackConfig& c,
                                     std::mt19937_64& rng, std::vector<TruePose>* poses = nullptr);

}  // namespace tcal
