#pragma once
/// @file sightings.hpp
/// The sightings CSV of SPEC section 3 and 5.3: INS attitude, encoder
/// readings and a target given by angles in n, by WGS84 positions, by a
/// star's ICRS catalogue entry or by the name of a solar-system body.
///
/// Conventions: degrees and metres as in the column names. Headings of any
/// finite value are accepted (360 and −10 are fine); pitch, roll and
/// elevations must lie in [−90, 90]; azimuths in [−360, 720].
///
/// The target of a row, first match wins (empty cells mean "not given", so
/// rows of different kinds can share a file):
///  1. `target_az_deg`, `target_el_deg` (frame n); the row's other target
///     cells are then not used (positions still give `range_m`);
///  2. the target position `target_lat_deg`, `target_lon_deg`, `target_h_m`
///     with the vehicle position: the direction from the turntable centre
///     (vehicle position + lever arm, SPEC 5.2; see lever_arm.hpp), range_m set;
///  3. a star: `target_ra_deg`, `target_dec_deg` (ICRS) and optionally
///     `target_pm_ra_mas_yr` (μα cos δ), `target_pm_dec_mas_yr`,
///     `target_parallax_mas`, `target_epoch` (Julian year, default 2000.0);
///  4. a body: `target_body` (sun, moon, mercury … neptune).
/// A row that fills both 2 and 3/4, or both 3 and 4, is an error. Stars and
/// bodies need `time_utc` (ISO 8601 UTC) and the vehicle position; optional
/// `dut1_s` (UT1 − UTC, default 0), `pressure_hpa`, `temperature_c`,
/// `relative_humidity` (0–1; each missing one from the standard atmosphere at
/// the vehicle's height, celestial.hpp; pressure 0 turns refraction off) and
/// `wavelength_um` (default: SightingRequirements::wavelength_um). Their
/// n-frame angles are the observed topocentric az/el (celestial.hpp); they
/// have no range and the lever arm is not applied (infinite distance: ≤ 1 mas
/// for the Moon with a 2 m arm).
///
/// Optional INS rate columns `ins_heading_rate_deg_s`, `ins_pitch_rate_deg_s`,
/// `ins_roll_rate_deg_s` (all three or none, SPEC 5.1) fill
/// Sighting::ins_rate_deg_s, which attitude_at() uses. A `time_utc` column
/// (ISO 8601 UTC) fills Sighting::time_utc_ns.

#include <cstdint>
#include <iosfwd>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "tcal/celestial.hpp"
#include "tcal/csv.hpp"
#include "tcal/direction.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/rotation.hpp"

namespace tcal {

/// Where a sighting's target direction came from.
enum class TargetSource { none, angles, positions, star, body };

struct Sighting {
  std::string id;        ///< the `id` column, else the 1-based row number
  std::size_t line = 0;  ///< line in the source file
  Attitude attitude;
  std::optional<AzElDeg> encoder;
  std::optional<AzElDeg> target_n;  ///< geographic angles of the target
  std::optional<GeodeticPosition> vehicle_position, target_position;
  std::optional<double> range_m;  ///< when positions are given (from the turntable centre)
  TargetSource target_source = TargetSource::none;
  /// A celestial target at a UTC beyond ERFA's trusted leap-second years.
  bool time_dubious = false;
  /// dH/dt, dP/dt, dR/dt in deg/s: the columns `ins_heading_rate_deg_s`,
  /// `ins_pitch_rate_deg_s`, `ins_roll_rate_deg_s` (SPEC 5.1), when present.
  std::optional<Eigen::Vector3d> ins_rate_deg_s;
  /// The `time_utc` column (utc_time.hpp), when filled: a continuous track's
  /// sightings are time-stamped, and the fit then allows for errors that
  /// successive sightings share.
  std::optional<std::int64_t> time_utc_ns;
};

/// The INS attitude at the turntable time of a sighting for a latency
/// (INS time − turntable time of the same instant, SPEC 5.1): attitude +
/// rate × latency, angle by angle (first order; the error is ½ |rate
/// derivative| latency², 5e-5° at 10°/s² and 10 ms). Without rates the
/// attitude is returned unchanged.
Attitude attitude_at(const Sighting& s, double latency_s);

struct SightingRequirements {
  bool encoder = false;  ///< encoder columns must exist and be filled in
  bool target = false;   ///< a target group must exist and be filled in
  double refraction_k = 0.0;  ///< terrestrial refraction for position targets
  /// Turntable centre relative to the vehicle position point, frame i,
  /// metres (SPEC 5.2); applied to position targets with the row's attitude.
  Eigen::Vector3d lever_arm_i_m = Eigen::Vector3d::Zero();
  /// Wavelength for the refraction of stars and bodies without a
  /// `wavelength_um` cell (a filled cell wins).
  double wavelength_um = kDefaultWavelengthUm;
  /// The INS attitude columns must exist (false for `tcal target`, which
  /// needs an attitude only to apply a lever arm).
  bool attitude = true;
  /// Attitude of rows in a file without attitude columns (`tcal target
  /// --attitude`); only used for the lever arm.
  std::optional<Attitude> fixed_attitude = std::nullopt;
  /// Read `target_az_deg`, `target_el_deg` as a target (false for `tcal
  /// target`, which writes them).
  bool angle_targets = true;
};

/// Binds the sightings columns of a CSV header and parses its rows.
class SightingParser {
 public:
  /// Throws tcal::InputError (at the header line) when a required column or
  /// half of a column group is missing.
  SightingParser(const CsvReader& reader, SightingRequirements req);

  /// Parses a row; fields that are required but empty, not numbers or out of
  /// range throw with the row's line and the field's column.
  Sighting parse(const CsvRow& row) const;

  bool has_target() const {
    return tgt_az_.has_value() || pos_[3].has_value() || ra_.has_value() || body_.has_value();
  }
  /// Rows so far whose celestial target had a dubious UTC (ERFA's warning).
  std::size_t dubious_time_rows() const { return dubious_rows_; }

 private:
  void parse_celestial(const CsvRow& row, Sighting& s) const;
  /// Throws at a header column that is not a sightings column but is a
  /// likely misspelling of one the file lacks.
  void refuse_near_misses() const;

  const CsvReader& r_;
  SightingRequirements req_;
  std::optional<std::size_t> id_, heading_, pitch_, roll_, enc_az_, enc_el_, tgt_az_, tgt_el_;
  std::optional<std::size_t> pos_[6];  ///< vehicle lat, lon, h, target lat, lon, h
  std::optional<std::size_t> rate_[3];
  std::optional<std::size_t> ra_, dec_, pm_ra_, pm_dec_, parallax_, epoch_, body_, time_, dut1_,
      pressure_, temperature_, humidity_, wavelength_;
  mutable std::size_t dubious_rows_ = 0;
};

/// "warning: …" for standard error when `rows` celestial rows had a dubious
/// UTC, else empty.
std::string dubious_time_warning(std::size_t rows);

/// Parses a sightings file row by row and hands each sighting to `each`
/// without keeping it, so that a large file need not be held (at least one
/// row; throws otherwise); returns the number of rows.
std::size_t for_each_sighting(std::istream& in, const std::string& source,
                              SightingRequirements req,
                              const std::function<void(const Sighting&)>& each);

/// Reads a whole sightings file (at least one row; throws otherwise); "-" is
/// standard input (named "<stdin>" in messages).
std::vector<Sighting> read_sightings(const std::string& path, SightingRequirements req);
std::vector<Sighting> read_sightings(std::istream& in, const std::string& source,
                                     SightingRequirements req);

}  // namespace tcal
