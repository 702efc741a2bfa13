#pragma once
/// @file mount_model.hpp
/// The turntable's own geometry: encoder readings ↔ line of sight in frame t.
///
/// Conventions: frame t (SPEC section 1): Z along the azimuth axis, X along
/// the elevation axis at azimuth-encoder zero, Y the LOS of an ideal
/// turntable at zero encoders. Encoder azimuth A turns clockwise seen from
/// above (towards +X), encoder elevation E raises the LOS. Terms in radians;
/// in files they are `*_deg`. Every term is a rigorous rotation:
///
///   v_t = Rz(−A) · Ry(−NPAE) · Rx(E′) · (sin CA, cos CA, 0)ᵀ,
///   E′  = E + IE − TF · cos(E + IE),
///
/// with Rz, Ry, Rx *active* right-hand rotations of a vector. So
///  * IE   — elevation index: the LOS elevation when the encoder reads 0;
///           the true elevation is the reading plus IE.
///  * CA   — collimation: the LOS leans from the plane perpendicular to the
///           elevation axis towards the right-hand end of that axis (+X at
///           A = 0). Small-angle effect: ΔA ≈ +CA / cos E.
///  * NPAE — non-perpendicularity of the axes: the right-hand end of the
///           elevation axis is raised by NPAE above the plane perpendicular to
///           the azimuth axis. Small-angle effect: ΔA ≈ −NPAE · tan E.
///  * TF   — tube flexure: the LOS sags down by TF · cos E (Hooke's law);
///           positive TF lowers a horizontal LOS.
/// The azimuth index and the azimuth-axis tilts (TPOINT's IA, AN, AW) are not
/// here: the INS-to-turntable rotation `T_i_t` absorbs them.

#include <Eigen/Core>
#include <array>
#include <string>

#include "tcal/direction.hpp"

namespace tcal {

/// Identifiers of the mount terms, in their fixed order.
enum class MountTerm { IE = 0, CA = 1, NPAE = 2, TF = 3 };
inline constexpr int kMountTermCount = 4;
/// "IE", "CA", "NPAE", "TF".
const char* mount_term_name(MountTerm t);

struct MountModel {
  /// Values in radians, indexed by MountTerm.
  std::array<double, kMountTermCount> term_rad{};

  double& operator[](MountTerm t) { return term_rad[static_cast<int>(t)]; }
  double operator[](MountTerm t) const { return term_rad[static_cast<int>(t)]; }
  bool is_ideal() const;

  /// LOS unit vector in t for encoder readings (degrees). Exact (no
  /// small-angle approximation).
  Eigen::Vector3d los_from_encoder(const AzElDeg& encoder) const;

  /// Encoder readings that put the LOS on `v_t` (any non-zero length):
  /// the exact inverse of los_from_encoder, by Newton iteration to 1e-11°
  /// (≈4e-8″). For an ideal mount this is azel_from_direction. Near the
  /// zenith the azimuth is taken as `az_hint_deg`. Throws tcal::ModelError
  /// when the direction is out of the mount's reach (e.g. |CA| too large for
  /// an elevation near ±90°) and the iteration does not converge.
  AzElDeg encoder_from_los(const Eigen::Vector3d& v_t, double az_hint_deg = 0.0) const;
};

/// Generic form of the mount model for any scalar (used by Ceres' automatic
/// differentiation): `terms` = {IE, CA, NPAE, TF} in radians, encoder angles
/// in radians; writes the LOS unit vector to `v`.
template <typename T>
void mount_los(const T* terms, const T& az_rad, const T& el_rad, T* v);

}  // namespace tcal

#include "tcal/mount_model_impl.hpp"
