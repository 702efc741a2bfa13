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

}  // namespace tcal
