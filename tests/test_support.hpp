#pragma once
// Shared helpers of the unit tests: seeded random draws.
#include <Eigen/Core>
#include <random>

#include "tcal/direction.hpp"
#include "tcal/mount_model.hpp"
#include "tcal/rotation.hpp"

namespace tcal::test {

inline constexpr unsigned kSeed = 20130301u;

inline double uniform(std::mt19937_64& rng, double lo, double hi) {
  return std::uniform_real_distribution<double>(lo, hi)(rng);
}

/// Euler angles (radians) of a random mounting within ±`max_deg`.
inline EulerRad random_euler(std::mt19937_64& rng, double max_deg) {
  const double m = max_deg * 3.14159265358979323846 / 180.0;
  return {uniform(rng, -m, m), uniform(rng, -m, m), uniform(rng, -m, m)};
}

inline Attitude random_attitude(std::mt19937_64& rng, double tilt_deg = 10.0) {
  return {uniform(rng, 0.0, 360.0), uniform(rng, -tilt_deg, tilt_deg),
          uniform(rng, -tilt_deg, tilt_deg)};
}

/// A mount with every term of the table drawn within ±`max_deg`, except TX
/// (∝ cot E, undefined at the horizon), which is drawn only when `with_tx`.
inline MountModel random_mount(std::mt19937_64& rng, double max_deg, bool with_tx = false) {
  MountModel m;
  for (auto& v : m.term_rad) v = uniform(rng, -max_deg, max_deg) * 3.14159265358979323846 / 180.0;
  if (!with_tx) m[MountTerm::TX] = 0.0;
  return m;
}

}  // namespace tcal::test
