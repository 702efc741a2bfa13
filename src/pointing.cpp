#include "tcal/pointing.hpp"

#include <fmt/format.h>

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

std::string pointing_domain_text(double el_lo_deg, double el_hi_deg, double az_from_deg,
                                 double az_to_deg) {
  const std::string az = az_from_deg == 0.0 && az_to_deg == 360.0
                             ? std::string("all azimuths")
                             : fmt::format("azimuths {:.1f}° to {:.1f}° clockwise", az_from_deg,
                                           az_to_deg);
  return fmt::format(
      "where the sightings are: encoder elevations {:.1f}° to {:.1f}°, {}; not predicted "
      "elsewhere",
      el_lo_deg, el_hi_deg, az);
}

}  // namespace tcal
