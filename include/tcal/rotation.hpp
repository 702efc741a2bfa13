#pragma once
/// @file rotation.hpp
/// The paper's rotation sequence (eq. 1-3) and the INS attitude matrix (eq. 7).
///
/// Conventions (SPEC section 1):
///  * Matrices are *passive* (frame) transforms: `T_a_b` maps coordinates of a
///    vector in frame a to frame b, `v_b = T_a_b * v_a`.
///  * T_z(α), T_x(β), T_y(γ) turn the frame by +α, +β, +γ about its own z, x
///    and y axes (right hand); eq. 1 is `T(α,β,γ) = T_y(γ) T_x(β) T_z(α)`.
///  * Angles in radians here; degree wrappers sit at the interfaces.

#include <Eigen/Core>

namespace tcal {

/// The three angles of eq. 1, radians.
struct EulerRad {
  double alpha_rad = 0.0;  ///< about z, first
  double beta_rad = 0.0;   ///< about the once-turned x, second
  double gamma_rad = 0.0;  ///< about the twice-turned y, third
};

/// INS attitude, degrees (SPEC section 1): heading clockwise from north,
/// pitch nose up positive, roll right side down positive.
struct Attitude {
  double heading_deg = 0.0;
  double pitch_deg = 0.0;
  double roll_deg = 0.0;
};

/// Frame turned by +a about z: [[c, s, 0], [-s, c, 0], [0, 0, 1]].
Eigen::Matrix3d frame_rot_z(double a_rad);
/// Frame turned by +b about x: [[1, 0, 0], [0, c, s], [0, -s, c]].
Eigen::Matrix3d frame_rot_x(double b_rad);
/// Frame turned by +g about y: [[c, 0, -s], [0, 1, 0], [s, 0, c]].
Eigen::Matrix3d frame_rot_y(double g_rad);

/// Eq. 1: `T(α,β,γ) = T_y(γ) T_x(β) T_z(α)`, written out element by element
/// as in the paper (exact to rounding, ≈1e-16).
Eigen::Matrix3d euler_to_matrix(const EulerRad& e);

/// Eq. 3, the inverse of eq. 1: α = atan2(−T21, T22), β = asin(T23),
/// γ = atan2(−T13, T33), with β computed as atan2(T23, hypot(T21, T22)) for
/// full accuracy near ±90°. At the singularity |β| = 90° (α and γ turn about
/// the same axis) γ is set to 0 and α carries the whole turn, so the result
/// is finite and `euler_to_matrix(matrix_to_euler(T)) == T` to ≈1e-15.
/// α, γ in (−π, π], β in [−π/2, π/2].
EulerRad matrix_to_euler(const Eigen::Matrix3d& T);

/// Eq. 7: `T_n_i = T(−H, P, R)`, geographic (ENU) to INS frame.
Eigen::Matrix3d T_n_i_from_attitude(const Attitude& att);

/// True when `R` is a proper rotation: ‖RᵀR − I‖_max ≤ tol and det R > 0.
bool is_rotation(const Eigen::Matrix3d& R, double tol = 1e-9);

/// Orthogonality defect ‖RᵀR − I‖_max: how far a matrix is from a rotation.
double orthogonality_error(const Eigen::Matrix3d& R);

/// Angle of the rotation `A Bᵀ` (the smallest angle turning B into A), rad.
double rotation_angle_between(const Eigen::Matrix3d& A, const Eigen::Matrix3d& B);

/// Eq. 1 for any scalar (Ceres Jets): the same element formulas as
/// euler_to_matrix.
template <typename T>
Eigen::Matrix<T, 3, 3> euler_to_matrix_t(const T& alpha, const T& beta, const T& gamma);

/// Eq. 3 for any scalar, away from the singularity |β| = 90° (used for
/// derivatives of the angles; matrix_to_euler handles the singular case).
template <typename T>
Eigen::Matrix<T, 3, 1> matrix_to_euler_t(const Eigen::Matrix<T, 3, 3>& m);

}  // namespace tcal

#include "tcal/rotation_impl.hpp"
