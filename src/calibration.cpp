#include "tcal/calibration.hpp"

#include "tcal/angle.hpp"

namespace tcal {

const char* to_string(CalibrationKind k) { return k == CalibrationKind::coarse ? "coarse" : "fine"; }

Eigen::Matrix3d Calibration::T_n_t(const Attitude& att) const {
  if (kind == CalibrationKind::coarse) {
    return T_n_i_from_attitude(
        {att.heading_deg, att.pitch_deg + delta_pitch_deg, att.roll_deg + delta_roll_deg});
  }
  return T_i_t * T_n_i_from_attitude(att);
}

}  // namespace tcal
