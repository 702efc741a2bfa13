#pragma once
/// @file calibration_json.hpp
/// The calibration JSON of SPEC section 3 (schema in docs/calibration-format.md).
///
/// Conventions: `T_i_t` row-major, `v_t = T_i_t v_i`; every angle in degrees
/// with a `_deg` suffix. A file with only `format`, `version`, `kind` and
/// `T_i_t` is a valid fine calibration (ideal turntable).

#include <string>

#include "tcal/calibration.hpp"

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

}  // namespace tcal
