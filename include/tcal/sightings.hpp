#pragma once
/// @file sightings.hpp
/// The sightings CSV of SPEC section 3: INS attitude, encoder readings and a
/// target given by angles in n or by WGS84 positions.
///
/// Conventions: degrees and metres as in the column names. The target of a
/// row is the one of its angle columns when present, else the one computed
/// from the six position columns (geodesy.hpp). Headings of any finite value
/// are accepted (360 and −10 are fine); pitch, roll and elevations must lie
/// in [−90, 90]; azimuths in [−360, 720].

#include <iosfwd>
#include <optional>
#include <string>
#include <vector>

#include "tcal/csv.hpp"
#include "tcal/direction.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/rotation.hpp"

namespace tcal {

struct Sighting {
  std::string id;        ///< the `id` column, else the 1-based row number
  std::size_t line = 0;  ///< line in the source file
  Attitude attitude;
  std::optional<AzElDeg> encoder;
  std::optional<AzElDeg> target_n;  ///< geographic angles of the target
  std::optional<GeodeticPosition> vehicle_position, target_position;
  std::optional<double> range_m;  ///< when positions are given
  /// dH/dt, dP/dt, dR/dt in deg/s: the columns `ins_heading_rate_deg_s`,
  /// `ins_pitch_rate_deg_s`, `ins_roll_rate_deg_s` (SPEC 5.1), when present.
  std::optional<Eigen::Vector3d> ins_rate_deg_s;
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
  double refraction_k = 0.0;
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

  bool has_encoder() const { return enc_az_.has_value(); }
  bool has_target() const { return tgt_az_.has_value() || pos_[0].has_value(); }

 private:
  const CsvReader& r_;
  SightingRequirements req_;
  std::optional<std::size_t> id_, heading_, pitch_, roll_, enc_az_, enc_el_, tgt_az_, tgt_el_;
  std::optional<std::size_t> pos_[6];
  std::optional<std::size_t> rate_[3];
};

/// Reads a whole sightings file (at least one row; throws otherwise); "-" is
/// standard input (named "<stdin>" in messages).
std::vector<Sighting> read_sightings(const std::string& path, SightingRequirements req);
std::vector<Sighting> read_sightings(std::istream& in, const std::string& source,
                                     SightingRequirements req);

}  // namespace tcal
