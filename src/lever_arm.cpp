#include "tcal/lever_arm.hpp"

#include <cmath>

#include "tcal/error.hpp"

namespace tcal {

Eigen::Vector3d lever_arm_n_m(const Attitude& att, const Eigen::Vector3d& lever_arm_i_m) {
  return T_n_i_from_attitude(att).transpose() * lever_arm_i_m;
}

void validate_lever_arm(const Eigen::Vector3d& l, const std::string& what) {
  if (!l.allFinite() || l.norm() > 1000.0)
    throw InputError(what + ": the lever arm must be finite and at most 1000 m long");
}

TargetAngles target_angles_from_centre(const GeodeticPosition& vehicle, const Attitude& att,
                                       const Eigen::Vector3d& lever_arm_i_m,
                                       const GeodeticPosition& target, double refraction_k) {
  validate_lever_arm(lever_arm_i_m, "lever arm");
  return target_angles(vehicle, lever_arm_n_m(att, lever_arm_i_m), target, refraction_k);
}

}  // namespace tcal
