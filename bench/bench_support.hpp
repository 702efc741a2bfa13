#pragma once
// Shared by the accuracy benchmarks: the verification figure.
#include <cmath>
#include <vector>

#include "tcal/pointing.hpp"
#include "tcal/simulate.hpp"

namespace tcal::bench {

/// RMS pointing error of `cal` on the verification sightings `v`, against
/// the true target directions of their poses, degrees; the attitude taken
/// at the calibration's latency, as `tcal display` and `tcal verify` do.
inline double rms_error(const Calibration& cal, const std::vector<Sighting>& v,
                        const std::vector<TruePose>& truth) {
  double s = 0;
  for (std::size_t k = 0; k < v.size(); ++k) {
    const PointingError e = pointing_error(display(cal, attitude_at(v[k], cal.latency_s), *v[k].encoder), truth[k].target_n);
    s += e.total_deg * e.total_deg;
  }
  return std::sqrt(s / v.size());
}

}  // namespace tcal::bench
