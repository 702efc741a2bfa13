#include "tcal/pointing.hpp"

#include "tcal/angle.hpp"

namespace tcal {

AzElDeg guide(const Calibration& cal, const Attitude& att, const AzElDeg& target_n,
              double az_hint_deg) {
  const Eigen::Vector3d v_t = cal.T_n_t(att) * direction_from_azel(target_n);
  return cal.mount.encoder_from_los(v_t, az_hint_deg);
}

AzElDeg display(const Calibration& cal, const Attitude& att, const AzElDeg& encoder) {
  const Eigen::Vector3d v_n = cal.T_n_t(att).transpose() * cal.mount.los_from_encoder(encoder);
  return azel_from_direction(v_n);
}

PointingError pointing_error(const AzElDeg& shown, const AzElDeg& truth) {
  return {azimuth_difference_deg(shown.az_deg, truth.az_deg), shown.el_deg - truth.el_deg,
          angle_between_deg(direction_from_azel(shown), direction_from_azel(truth))};
}

}  // namespace tcal
