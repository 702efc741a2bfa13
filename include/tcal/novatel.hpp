#pragma once
/// @file novatel.hpp
/// NovAtel OEM ASCII logs of an INS log (SPEC 5.1): `#INSPVAA` (long
/// header) and `%INSPVASA` (short header), the SPAN INS position, velocity
/// and attitude solution.
///
/// Where the format is defined: NovAtel OEM7 Commands and Logs Reference
/// Manual (OM-20000169), "ASCII" message structure (long header `#` …
/// `;`, short header `%` …, 32-bit CRC `*xxxxxxxx`, computed over the bytes
/// between the sync character and `*`, exclusive), "32-Bit CRC"
/// (CalculateBlockCRC32: reflected polynomial 0xEDB88320, initial value 0,
/// no final inversion), and the SPAN logs INSPVA / INSPVAS: body fields
/// GPS week, seconds of week, latitude, longitude, ellipsoidal height,
/// north/east/up velocity, roll, pitch, azimuth, INS status.
///
/// Conventions (OEM7 manual, INSPVA; SPAN vehicle frame X right, Y forward,
/// Z up — the i frame of SPEC section 1):
///  * "Roll: right-handed rotation from local level around the y-axis":
///    about Y (forward), right handed, turns +Z towards +X, i.e. the right
///    side goes down — SPEC's roll R, same sign.
///  * "Pitch: right-handed rotation from local level around the x-axis":
///    about X (right), right handed, turns +Y towards +Z, i.e. the nose goes
///    up — SPEC's pitch P, same sign.
///  * "Azimuth: left-handed rotation around the z-axis, clockwise from
///    north" — SPEC's heading H.
///  * The SPAN Euler sequence is azimuth about z, then pitch about x, then
///    roll about y ("Z-X-Y"), which is eq. 1's `T_y(γ) T_x(β) T_z(α)`:
///    `T_n_i = T(−azimuth, pitch, roll)` (eq. 7). So the conversion to SPEC
///    is H = azimuth, P = pitch, R = roll with no sign change; tests check
///    it on matrices, not only on the names.
///  * Times: GPS week and seconds (GPS time scale) → the continuous UTC
///    scale of utc_time.hpp (a record in a leap second is dated 23:59:60.x).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace tcal::novatel {

/// NovAtel's 32-bit CRC of `data` (OEM7 manual, "32-Bit CRC"): zlib's CRC-32
/// (reflected, polynomial 0xEDB88320) without its initial and final inversion.
std::uint32_t crc32(std::string_view data);

/// The body of INSPVA / INSPVAS.
struct Inspva {
  int week = 0;
  double seconds_of_week = 0.0;
  double lat_deg = 0.0, lon_deg = 0.0;
  double height_m = 0.0;  ///< ellipsoidal height (WGS84)
  double v_north_m_s = 0.0, v_east_m_s = 0.0, v_up_m_s = 0.0;
  double roll_deg = 0.0, pitch_deg = 0.0, azimuth_deg = 0.0;
  std::string status;  ///< e.g. INS_SOLUTION_GOOD
  /// UTC of the solution, ns on the scale of utc_time.hpp (gps_to_unix_utc_ns).
  std::int64_t utc_ns() const;
  /// True for the statuses whose attitude is valid: INS_SOLUTION_GOOD,
  /// INS_ALIGNMENT_COMPLETE, INS_HIGH_VARIANCE, INS_SOLUTION_FREE.
  bool attitude_valid() const;
};

enum class Status { ok, unsupported, corrupt };

struct ParseResult {
  Status status = Status::corrupt;
  std::string type;     ///< "INSPVAA", "INSPVASA", or the log name
  std::string problem;  ///< why a line is corrupt
  std::optional<Inspva> inspva;
};

/// Parses one ASCII line (trailing CR/LF and blanks allowed). Never throws.
ParseResult parse_line(std::string_view line);

}  // namespace tcal::novatel
