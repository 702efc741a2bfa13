#pragma once
/// @file lever_arm.hpp
/// Target directions from the turntable's rotation centre when it is not at
/// the point whose position the vehicle columns give (SPEC 5.2).
///
/// Conventions: the lever arm `lever_arm_i_m` is the turntable centre minus
/// the vehicle position point, in the INS frame i (X right, Y forward, Z up),
/// metres. In frame n (ENU at the vehicle) it is `T_n_i(att)ᵀ lever_arm_i_m`
/// (T_n_i passive, eq. 7). The direction of a target is `target − centre`
/// expressed in the ENU frame n *at the vehicle*, not at the centre: frame n
/// is defined at the vehicle (SPEC section 1) and it is the frame the INS
/// attitude, hence T_n_t = T_i_t T_n_i, refers to. (ENU at the centre would
/// turn by lever/R ≈ 0.06″ for 2 m, which that choice avoids rather than
/// neglects.) Exact for any range: a 2 m arm is 0.11° at 1 km, 0.57° at 200 m.

#include <Eigen/Core>

#include "tcal/geodesy.hpp"
#include "tcal/rotation.hpp"

namespace tcal {

/// The lever arm in frame n at the vehicle: `T_n_i(att)ᵀ lever_arm_i_m`.
Eigen::Vector3d lever_arm_n_m(const Attitude& att, const Eigen::Vector3d& lever_arm_i_m);

/// Throws tcal::InputError unless every component is finite and the arm is
/// at most 1000 m long; `what` names it in the message.
void validate_lever_arm(const Eigen::Vector3d& lever_arm_i_m, const std::string& what);

/// Azimuth, elevation (frame n at the vehicle) and slant range of `target`
/// from the turntable centre, exact on WGS84 (GeographicLib, round-off
/// ≈1e-9 m); `refraction_k` as in target_angles(). Throws tcal::InputError
/// when the target is within 1 mm of the centre or the inputs are invalid.
TargetAngles target_angles_from_centre(const GeodeticPosition& vehicle, const Attitude& att,
                                       const Eigen::Vector3d& lever_arm_i_m,
                                       const GeodeticPosition& target, double refraction_k = 0.0);

}  // namespace tcal
