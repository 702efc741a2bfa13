#pragma once
// Shared helpers of the unit tests: seeded random draws.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <random>

#include "tcal/direction.hpp"
#include "tcal/geodesy.hpp"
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

#ifdef TCAL_CARTCONVERT
/// GeographicLib's own CartConvert (an independent reference) on `p`: its
/// geocentric (ECEF) coordinates, or with `origin` the local ENU ones there.
/// NaN when the tool fails.
inline Eigen::Vector3d cartconvert(const GeodeticPosition& p,
                                   const GeodeticPosition* origin = nullptr) {
  char local[160] = "";
  if (origin)
    std::snprintf(local, sizeof local, " -l %.15g %.15g %.15g", origin->lat_deg, origin->lon_deg,
                  origin->h_m);
  char cmd[512];
  std::snprintf(cmd, sizeof cmd, "echo '%.15g %.15g %.15g' | %s -p 9%s", p.lat_deg, p.lon_deg,
                p.h_m, TCAL_CARTCONVERT, local);
  FILE* f = popen(cmd, "r");
  EXPECT_NE(f, nullptr);
  Eigen::Vector3d v = Eigen::Vector3d::Constant(NAN);
  if (f) {
    if (std::fscanf(f, "%lf %lf %lf", &v.x(), &v.y(), &v.z()) != 3) v.setConstant(NAN);
    pclose(f);
  }
  return v;
}
#endif

}  // namespace tcal::test
