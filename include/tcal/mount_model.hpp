#pragma once
/// @file mount_model.hpp
/// The turntable's own geometry: encoder readings ↔ line of sight in frame t,
/// as a table of named terms (TPOINT's alt-az model less what `T_i_t` absorbs).
///
/// Conventions: frame t (SPEC section 1): Z along the azimuth axis, X along
/// the elevation axis at azimuth-encoder zero, Y the LOS of an ideal
/// turntable at zero encoders. Encoder azimuth A turns clockwise seen from
/// above (towards +X), encoder elevation E raises the LOS. Terms in radians;
/// in files `*_deg`. Every term enters a rigorous (exact) model:
///
///   E0  = E + IE                          (index-corrected elevation)
///   A′  = A  + Σ_az-shift  c_j f_j(A, E0)
///   E′  = E0 + Σ_el-shift  c_j f_j(A, E0)
///   v_t = Rz(−A′) · Ry(−NPAE) · Rx(E′) · (sin CA, cos CA, 0)ᵀ
///
/// with Rz, Ry, Rx *active* right-hand rotations of a vector. So, in the
/// sense "true LOS minus encoder reading" (small-angle effects):
///  * IE   — elevation index: ΔE = +IE.
///  * CA   — collimation: the LOS leans towards the right-hand end of the
///           elevation axis: ΔA ≈ +CA / cos E.
///  * NPAE — the right-hand end of the elevation axis is raised by NPAE:
///           ΔA ≈ −NPAE · tan E.
///  * TF   — tube flexure (Hooke's law), the LOS sags: ΔE = −TF · cos E0.
///  * TX   — tube flexure, tangent law: ΔE = −TX · cot E0 (undefined at the
///           horizon; offered to the automatic selection only on data whose
///           elevations keep |cot E| ≤ 10).
///  * HASA, HACA, HASA2, HACA2, HASA3, HACA3 — azimuth harmonics:
///           ΔA = c · sin/cos(k·A) (k = 1: encoder eccentricity of the
///           azimuth ring; k = 3: a three-point bearing or ring mounting).
///  * HZSA, HZCA, HZSA2, HZCA2 — zenith-distance harmonics in azimuth:
///           ΔZD = c · sin/cos(k·A), so ΔE = −c · sin/cos(k·A).
///  * HESE, HESE2, HECE2 — elevation harmonics in elevation:
///           ΔE = c · sin/cos(k·E0) (HESE: elevation-ring eccentricity with
///           the index). TPOINT's HECE is −TF exactly, so tcal names it TF.
/// A shift term can be fitted only on data where its basis stays within
/// ±kMaxTermBasis (TX near the horizon cannot).
/// The azimuth index and the azimuth-axis tilts (TPOINT's IA, AN, AW) are not
/// here: the INS-to-turntable rotation `T_i_t` absorbs them. docs/mount-model.md
/// gives each term's mapping to TPOINT's sign.
///
/// Adding a term: one enumerator in MountTerm and one row in kMountTermTable
/// (a shift of A or E with a basis function, or a new rigorous role).

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>
#include <string_view>

#include "tcal/direction.hpp"

namespace tcal {

/// Identifiers of the mount terms, in the table's order.
enum class MountTerm {
  IE, CA, NPAE, TF, TX,
  HASA, HACA, HASA2, HACA2, HASA3, HACA3,
  HZSA, HZCA, HZSA2, HZCA2,
  HESE, HESE2, HECE2,
  count_
};
inline constexpr int kMountTermCount = static_cast<int>(MountTerm::count_);

/// How a term enters the model above.
enum class TermRole { el_index, collimation, npae, az_shift, el_shift };
/// Basis functions of the shift terms, of the encoder azimuth A and the
/// index-corrected elevation E0 (k = the term's harmonic order).
enum class TermBasis { none, sin_kA, cos_kA, sin_kE, cos_kE, cot_E };

/// Physical terms describe a known mechanism; harmonics are empirical and
/// the automatic selection offers them only once no physical term helps.
enum class TermFamily { physical, harmonic };

struct MountTermDef {
  MountTerm id;
  const char* name;  ///< TPOINT's name
  /// TF and TX are two laws of tube flexure (cos E and cot E), not
  /// alternatives: a real tube can show both, and real runs need both
  /// (MMT 2020-07-08: TX −2.1″ at 6σ beside TF; bench/bench_cv_tpoint.py).
  TermFamily family;
  TermRole role;
  TermBasis basis;
  int k;             ///< harmonic order
  double sign;       ///< the shift is sign · value · basis
  const char* meaning;
};

/// Largest |basis| a fitted shift term may have on the data (|cot E| ≤ 10
/// means |E| ≥ 5.7° for TX).
inline constexpr double kMaxTermBasis = 10.0;

/// The term table, indexed by MountTerm.
extern const std::array<MountTermDef, kMountTermCount> kMountTermTable;

/// "IE", "CA", ... (TPOINT's names).
const char* mount_term_name(MountTerm t);
/// The term of a name, or nothing.
std::optional<MountTerm> mount_term_from_name(std::string_view name);
/// All names, comma separated (for messages).
std::string mount_term_names();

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
  /// the exact inverse of los_from_encoder, by Newton iteration (Jacobian by
  /// automatic differentiation) to 1e-11° (≈4e-8″). For an ideal mount this
  /// is azel_from_direction. Near the zenith the azimuth is taken as
  /// `az_hint_deg`. Throws tcal::ModelError when the direction is out of the
  /// mount's reach (e.g. |CA| too large for an elevation near ±90°), the
  /// iteration does not converge, or the reading would leave [−90°, 90°].
  AzElDeg encoder_from_los(const Eigen::Vector3d& v_t, double az_hint_deg = 0.0) const;
};

/// Value of a shift term's basis function at encoder azimuth `az` and
/// index-corrected elevation `e0` (radians), for any scalar type.
template <typename T>
T mount_term_basis(const MountTermDef& d, const T& az, const T& e0);

/// Generic form of the mount model for any scalar (Ceres Jets): `terms` holds
/// kMountTermCount values in radians (MountTerm order), encoder angles in
/// radians; writes the LOS unit vector to `v`.
template <typename T>
void mount_los(const T* terms, const T& az_rad, const T& el_rad, T* v);

}  // namespace tcal

#include "tcal/mount_model_impl.hpp"
