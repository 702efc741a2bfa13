#pragma once
/// @file turntable_log.hpp
/// The turntable log of SPEC 5.1 (encoder and tracker samples on the
/// turntable's clock) and the tracker-offset correction of the LOS.
///
/// Conventions: a CSV (csv.hpp rules) with `time_utc` (ISO 8601 UTC,
/// fractional seconds), `encoder_az_deg`, `encoder_el_deg` (the LOS in t,
/// SPEC section 1), optionally `tracker_x_deg`, `tracker_y_deg` (the
/// target's offset from the boresight in the image, x to the right, y up,
/// degrees, both or neither) and `locked` (1 when the tracker holds the
/// target; 0 rows are not sightings), and a target: the target columns of
/// SPEC section 3, carried unchanged, or a `target` column naming a row of
/// a targets table (read_target_table).
///
/// Tracker offset (SPEC 5.1): the LOS frame L has x along the elevation
/// axis, y along the LOS, z up (perpendicular to the LOS in its vertical
/// plane; camera roll zero). For an ideal turntable reading (A, E), the
/// passive transform from t to L is `T_t_L = T(−A, E, 0) = T_x(E) T_z(−A)`
/// (eq. 1; the −A because azimuth turns clockwise, as the heading in eq. 7),
/// so the target's direction is `v_t = T_t_Lᵀ u(x, y)` and the corrected
/// encoder reading is the az/el of v_t. For small offsets this is
/// A' ≈ A + x / cos E, E' ≈ E + y.
#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "tcal/csv.hpp"
#include "tcal/direction.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/utc_time.hpp"

namespace tcal {

/// The encoder reading of the target itself: the LOS (A, E) turned by the
/// tracker offset (x, y) as above. Exact (no small-angle step), ≈1e-14°.
AzElDeg correct_for_tracker(const AzElDeg& encoder, double tracker_x_deg, double tracker_y_deg);

/// A row of a targets table: n-frame angles or a WGS84 position.
struct TargetEntry {
  std::optional<AzElDeg> azel;               ///< target_az_deg, target_el_deg
  std::optional<GeodeticPosition> position;  ///< target_lat_deg, target_lon_deg, target_h_m
};

/// Reads a targets CSV with a `target` column (unique names) and either
/// `target_az_deg`, `target_el_deg` or `target_lat_deg`, `target_lon_deg`,
/// `target_h_m` filled in for each row. Throws tcal::InputError.
std::map<std::string, TargetEntry> read_target_table(const std::string& path);
std::map<std::string, TargetEntry> read_target_table(std::istream& in, const std::string& source);

struct TurntableSample {
  std::int64_t t_utc_ns = 0;  ///< UTC ns since 1970 (utc_time.hpp)
  AzElDeg encoder;
  std::optional<double> tracker_x_deg, tracker_y_deg;
  bool locked = true;
  std::string target;  ///< the `target` column's value, when present
};

/// Streams a turntable log row by row. A row that cannot be read
/// (truncated, wrong field count, bad time, a year outside
/// kMinYear..kMaxYear, bad number, not UTF-8) is skipped and counted per
/// kind; header errors throw. Time order (docs/logs.md "Time order"): a row
/// whose time_utc is far from its neighbours' (judge_time_stamp(),
/// tolerance max(kOrderToleranceS, 100 × the median interval)) is skipped
/// and counted as corrupt ("time stamp far from its neighbours"), and so is
/// a row within the tolerance that is out of place among rows in order
/// (ahead of the rows after it, or behind the two before it, while those
/// ascend: one row stamped 1.5 s late); other rows out of order by less
/// (a swapped pair, a chunk reordered) are passed on as they come; a log that runs backwards
/// beyond the tolerance (reversed, or spliced out of order: confirmed by
/// the rows after) throws tcal::InputError naming the line, and the first
/// line that went back. Memory stays constant (a look-ahead of
/// TimeStampScreen::kLookahead rows).
class TurntableLogReader {
 public:
  /// How far rows may go back in time and still be taken: the look-back of
  /// `tcal sightings`' INS window (InsStreamInterpolator::kRetentionS).
  static constexpr double kOrderToleranceS = 2.0;
  TurntableLogReader(std::istream& in, std::string source);
  const std::vector<std::string>& header() const { return csv_.header(); }
  const CsvReader& csv() const { return csv_; }
  bool has_tracker() const { return tx_.has_value(); }
  std::optional<std::size_t> target_column() const { return target_; }
  /// Next good row; false at the end. `row` holds its fields.
  bool next(CsvRow& row, TurntableSample& sample);
  std::size_t rows_read() const { return rows_; }
  std::size_t corrupt_total() const;
  const std::map<std::string, std::size_t>& corrupt() const { return corrupt_; }
  /// "LINE:COLUMN: message" of the first corrupt row, empty when none.
  const std::string& first_problem() const { return first_problem_; }

 private:
  struct Pending {
    CsvRow row;
    TurntableSample sample;
  };
  bool next_parsed(CsvRow& row, TurntableSample& sample);
  void count(const std::string& kind, const std::string& where);
  TimeStampScreen<Pending> screen_{static_cast<std::int64_t>(kOrderToleranceS * 1e9)};
  Pending spare_;  // the row being read; the caller's buffers come back to it
  bool out_of_place(std::int64_t t) const;
  std::int64_t latest_ = 0, prev_ = 0, prev2_ = 0;  // latest kept; the last two kept
  std::size_t kept_ = 0;
  std::size_t latest_line_ = 0, first_back_line_ = 0;
  CsvReader csv_;
  std::optional<std::size_t> time_, az_, el_, tx_, ty_, locked_, target_;
  std::size_t rows_ = 0;
  std::map<std::string, std::size_t> corrupt_;
  std::string first_problem_;
};

}  // namespace tcal
