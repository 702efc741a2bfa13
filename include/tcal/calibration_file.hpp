#pragma once
/// @file calibration_file.hpp
/// The calibration file a calibration writes, built from its result: the
/// fine calibration's (with its uncertainty, fit summary and noise) and the
/// coarse calibration's, their provenance, the per-sighting residual table,
/// and for a fixed mount the TPOINT equivalent of `T_i_t`. Above both the
/// estimators (fine.hpp, coarse.hpp) and the file format
/// (calibration_json.hpp), which reads and writes a Calibration without
/// knowing how it was made.
///
/// Conventions: as calibration_json.hpp (degrees with a `_deg` suffix,
/// `T_i_t` row-major).

#include <Eigen/Core>
#include <cstddef>
#include <ostream>
#include <string>

#include "tcal/calibration.hpp"
#include "tcal/calibration_json.hpp"
#include "tcal/coarse.hpp"
#include "tcal/fine.hpp"

namespace tcal {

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
