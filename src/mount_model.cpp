#include "tcal/mount_model.hpp"

#include <ceres/jet.h>

#include <Eigen/Dense>
#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/csv.hpp"
#include "tcal/error.hpp"

namespace tcal {

// clang-format off
const std::array<MountTermDef, kMountTermCount> kMountTermTable = {{
  {MountTerm::IE,    "IE",    TermFamily::physical, TermRole::el_index,    TermBasis::none,   0, +1, "elevation index"},
  {MountTerm::CA,    "CA",    TermFamily::physical, TermRole::collimation, TermBasis::none,   0, +1, "collimation"},
  {MountTerm::NPAE,  "NPAE",  TermFamily::physical, TermRole::npae,        TermBasis::none,   0, +1, "axes non-perpendicular"},
  {MountTerm::TF,    "TF",    TermFamily::physical, TermRole::el_shift,    TermBasis::cos_kE, 1, -1, "tube flexure, cos E"},
  {MountTerm::TX,    "TX",    TermFamily::physical, TermRole::el_shift,    TermBasis::cot_E,  1, -1, "tube flexure, cot E"},
  {MountTerm::HASA,  "HASA",  TermFamily::harmonic, TermRole::az_shift,    TermBasis::sin_kA, 1, +1, "azimuth ∝ sin A"},
  {MountTerm::HACA,  "HACA",  TermFamily::harmonic, TermRole::az_shift,    TermBasis::cos_kA, 1, +1, "azimuth ∝ cos A"},
  {MountTerm::HASA2, "HASA2", TermFamily::harmonic, TermRole::az_shift,    TermBasis::sin_kA, 2, +1, "azimuth ∝ sin 2A"},
  {MountTerm::HACA2, "HACA2", TermFamily::harmonic, TermRole::az_shift,    TermBasis::cos_kA, 2, +1, "azimuth ∝ cos 2A"},
  {MountTerm::HASA3, "HASA3", TermFamily::harmonic, TermRole::az_shift,    TermBasis::sin_kA, 3, +1, "azimuth ∝ sin 3A"},
  {MountTerm::HACA3, "HACA3", TermFamily::harmonic, TermRole::az_shift,    TermBasis::cos_kA, 3, +1, "azimuth ∝ cos 3A"},
  {MountTerm::HZSA,  "HZSA",  TermFamily::harmonic, TermRole::el_shift,    TermBasis::sin_kA, 1, -1, "zenith distance ∝ sin A"},
  {MountTerm::HZCA,  "HZCA",  TermFamily::harmonic, TermRole::el_shift,    TermBasis::cos_kA, 1, -1, "zenith distance ∝ cos A"},
  {MountTerm::HZSA2, "HZSA2", TermFamily::harmonic, TermRole::el_shift,    TermBasis::sin_kA, 2, -1, "zenith distance ∝ sin 2A"},
  {MountTerm::HZCA2, "HZCA2", TermFamily::harmonic, TermRole::el_shift,    TermBasis::cos_kA, 2, -1, "zenith distance ∝ cos 2A"},
  {MountTerm::HESE,  "HESE",  TermFamily::harmonic, TermRole::el_shift,    TermBasis::sin_kE, 1, +1, "elevation ∝ sin E"},
  {MountTerm::HESE2, "HESE2", TermFamily::harmonic, TermRole::el_shift,    TermBasis::sin_kE, 2, +1, "elevation ∝ sin 2E"},
  {MountTerm::HECE2, "HECE2", TermFamily::harmonic, TermRole::el_shift,    TermBasis::cos_kE, 2, +1, "elevation ∝ cos 2E"},
}};
// clang-format on

const char* mount_term_name(MountTerm t) { return kMountTermTable[static_cast<int>(t)].name; }

std::optional<MountTerm> mount_term_from_name(std::string_view name) {
  for (const auto& d : kMountTermTable)
    if (name == d.name) return d.id;
  return std::nullopt;
}

std::string mount_term_names() {
  std::string s;
  for (const auto& d : kMountTermTable) s += (s.empty() ? "" : ", ") + std::string(d.name);
  return s;
}

bool MountModel::is_ideal() const {
  for (double t : term_rad)
    if (t != 0.0) return false;
  return true;
}

Eigen::Vector3d MountModel::los_from_encoder(const AzElDeg& enc) const {
  Eigen::Vector3d v;
  mount_los(term_rad.data(), deg_to_rad(enc.az_deg), deg_to_rad(enc.el_deg), v.data());
  return v;
}

AzElDeg MountModel::encoder_from_los(const Eigen::Vector3d& v_t, double az_hint_deg) const {
  const AzElDeg target = azel_from_direction(v_t, az_hint_deg);
  if (is_ideal()) return target;
  // Newton on (az, el) with the error measured in the tangent plane of the
  // target direction, which stays well-conditioned as el → ±90°.
  using Jet = ceres::Jet<double, 2>;
  const Eigen::Vector3d u = direction_from_azel(target);
  const Eigen::Vector3d east = direction_from_azel_rad(deg_to_rad(target.az_deg) + kPi / 2, 0.0);
  const Eigen::Vector3d north = u.cross(east);  // completes (east, north, u)
  std::array<Jet, kMountTermCount> terms;
  for (int k = 0; k < kMountTermCount; ++k) terms[k] = Jet(term_rad[k]);
  double az = deg_to_rad(target.az_deg), el = deg_to_rad(target.el_deg) - (*this)[MountTerm::IE];
  const double tol = deg_to_rad(1e-11);
  for (int iter = 0; iter < 50; ++iter) {
    Jet w[3];
    mount_los(terms.data(), Jet(az, 0), Jet(el, 1), w);
    const Jet wu = w[0] * u[0] + w[1] * u[1] + w[2] * u[2];
    const Jet te = (w[0] * east[0] + w[1] * east[1] + w[2] * east[2]) / wu;
    const Jet tn = (w[0] * north[0] + w[1] * north[1] + w[2] * north[2]) / wu;
    Eigen::Matrix2d J;
    J << te.v[0], te.v[1], tn.v[0], tn.v[1];
    const Eigen::Vector2d step = J.fullPivLu().solve(-Eigen::Vector2d(te.a, tn.a));
    if (!step.allFinite()) break;
    az += step.x();
    el += step.y();
    if (std::abs(step.x()) * std::cos(el) < tol && std::abs(step.y()) < tol) {
      const AzElDeg x{wrap_0_360_deg(rad_to_deg(az)), rad_to_deg(el)};
      // The encoder reads elevations in [-90, 90] (what display accepts): a
      // command beyond is a direction the turntable cannot reach.
      if (!(std::abs(x.el_deg) <= 90.0))
        throw ModelError("the command elevation " + format_fixed(x.el_deg, 6) +
                         "° is outside [-90, 90]: the turntable cannot point there");
      return x;
    }
  }
  throw ModelError("mount model: no encoder reading reaches the requested direction");
}

}  // namespace tcal
