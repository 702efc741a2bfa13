#pragma once
/// @file calibration_json.hpp
/// The calibration JSON of SPEC section 3 (schema in docs/calibration-format.md).
///
/// Conventions: `T_i_t` row-major, `v_t = T_i_t v_i`; every angle in degrees
/// with a `_deg` suffix. A file with only `format`, `version`, `kind` and
/// `T_i_t` is a valid fine calibration (ideal turntable).

#include <cstddef>
#include <string>

#include "tcal/calibration.hpp"
#include "tcal/coarse.hpp"
#include "tcal/fine.hpp"

namespace tcal {

inline constexpr const char* kCalibrationFormat = "tcal-calibration";
inline constexpr int kCalibrationVersion = 1;

/// Parses a calibration. Throws tcal::InputError naming `source`, with the
/// line and column of a syntax error or of the offending key: wrong format
/// or version, unknown kind, a `T_i_t` that is not 3×3 finite numbers or not
/// a rotation to 1e-9 (‖RᵀR − I‖ and det R > 0), a coarse file without its
/// offsets, unknown mount terms.
Calibration parse_calibration(const std::string& text, const std::string& source);
Calibration read_calibration(const std::string& path);

/// The JSON text of a calibration (keys in a fixed, readable order; numbers
/// to 17 significant digits, so a write/read round trip is exact).
std::string calibration_to_json(const Calibration& cal);
/// Writes atomically (temporary file, then rename).
void write_calibration(const Calibration& cal, const std::string& path);

/// Where a calibration came from: the file's `provenance` block (the tool
/// and its version are added by the library).
struct Provenance {
  std::string command;       ///< "fine", "coarse"
  std::string input;         ///< input path, "-" for standard input, empty for none
  std::string input_sha256;  ///< of the bytes read; empty when not known
  std::string time_utc;      ///< ISO 8601; the current time when empty
};

/// The whole calibration file of a fine calibration (docs/calibration-format.md):
/// `T_i_t`, the mount terms, `parameters` keyed by block and name with their
/// σ, the `covariance` and `correlation` of the fitted parameters by name,
/// `uncertainty` (eq. 3 angles, predicted pointing σ), `fit` (summary, its
/// solver `status`, term selection, warnings, excluded ids), `noise_model`,
/// `provenance`, and for a fixed mount (every INS attitude 0) the TPOINT
/// `tpoint_equivalent` IA, AN, AW. A few KB whatever the number of
/// sightings: the per-sighting residuals go to write_residuals_csv().
Calibration fine_calibration_file(const FineResult& r, const FineOptions& o,
                                  std::size_t sightings, const Provenance& p);

/// What a coarse calibration file records besides the result.
struct CoarseFileInfo {
  ElectronicLevel level;
  std::string level_unit = "digits";
  double heading_tolerance_deg = 2.0;
  double fov_deg = 1.0;
};
/// The whole calibration file of a coarse calibration.
Calibration coarse_calibration_file(const CoarseResult& r, const CoarseInput& in,
                                    const CoarseFileInfo& info, const Provenance& p);

/// The per-sighting residual table of a fine calibration as CSV: id, line,
/// residual_az_deg (× cos E), residual_el_deg, residual_deg, normalized,
/// outlier (0/1). Angles to 9 decimals.
void write_residuals_csv(const FineResult& r, std::ostream& out);

/// TPOINT's azimuth index and azimuth-axis tilts equivalent to `T_i_t` for a
/// fixed mount (INS attitude 0, so T_i_t = T_n_t), degrees, as TPOINT
/// reports them for data files in the azimuth convention that
/// read_tpoint() reads (docs/mount-model.md): IA, AN, AW. Exact for the
/// tilts, first order in the coupling of IA with them; on the MMT run they
/// agree with TPOINT's fit to 0.01″.
struct TpointAxis {
  double IA_deg = 0, AN_deg = 0, AW_deg = 0;
};
TpointAxis tpoint_equivalent(const Eigen::Matrix3d& T_i_t);

}  // namespace tcal
