#pragma once
/// @file ins_log.hpp
/// An INS log as a time series of attitude (and position) in UTC, and its
/// interpolation to the turntable's time stamps (SPEC 5.1).
///
/// Conventions: times are UTC nanoseconds since 1970 (utc_time.hpp); attitudes
/// are SPEC section 1's (H, P, R) in degrees, whatever the log's own
/// convention was (nmea.hpp, novatel.hpp say how each converts); positions
/// are WGS84 latitude, longitude and ellipsoidal height. The attitude is
/// interpolated on the rotation group: SLERP between the passive matrices
/// `T_n_i` (eq. 7) of the bracketing samples, then back to (H, P, R) with
/// eq. 3; positions are interpolated linearly. Rates are the time
/// derivatives of H, P, R in deg/s from the bracketing samples (heading and
/// roll unwrapped), the `ins_*_rate_deg_s` columns of SPEC 5.1.
#include <Eigen/Core>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <iosfwd>
#include <limits>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tcal/csv.hpp"
#include "tcal/error.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/nmea.hpp"
#include "tcal/rotation.hpp"
#include "tcal/utc_time.hpp"

namespace tcal {

enum class InsLogFormat { nmea, novatel, csv };

/// "NMEA 0183", "NovAtel OEM ASCII", "CSV".
const char* to_string(InsLogFormat f);

struct AttitudeSample {
  std::int64_t t_utc_ns = 0;
  Attitude attitude;
};

struct PositionSample {
  std::int64_t t_utc_ns = 0;
  GeodeticPosition position;
  /// False for a fix without a height (an NMEA GGA with a null altitude or
  /// geoid separation): latitude and longitude hold, `position.h_m` is 0
  /// and means nothing.
  bool height_known = true;
};

struct InsLog {
  std::string source;
  InsLogFormat format = InsLogFormat::csv;
  std::vector<AttitudeSample> attitude;  ///< sorted by time, times distinct
  std::vector<PositionSample> position;  ///< sorted by time, times distinct
  std::size_t lines = 0;                 ///< non-blank lines read
  /// Corrupt lines (bad checksum or CRC, truncated, bad fields) per kind,
  /// e.g. "PASHR: bad checksum".
  std::map<std::string, std::size_t> corrupt;
  /// Valid lines not used, per kind, e.g. "GGA: no fix", "RMC: not used".
  std::map<std::string, std::size_t> ignored;
  std::size_t corrupt_total() const;
};

/// How INS logs are read (`tcal sightings` flags).
struct InsLogOptions {
  /// Which `$PASHR` INS status values mean an aligned INS (`--pashr-status`).
  nmea::PashrStatusFilter pashr_status;
};

/// Reads an INS log, detecting its format from the content, by the
/// plurality of its first 200 non-blank lines: NovAtel (lines starting with
/// `#` or `%`, an upper-case log name and `,`), NMEA (lines starting with
/// `$`), else the CSV form (`time_utc`, `ins_heading_deg`, `ins_pitch_deg`,
/// `ins_roll_deg`, optionally `vehicle_lat_deg`, `vehicle_lon_deg`,
/// `vehicle_h_m`). Corrupt lines are skipped and counted, and so are lines
/// whose data fields are null (NMEA "no data", apart), the lines of the other
/// text format (`ignored`), and stamps far from their neighbours
/// (InsLogReader::next); the rest is sorted (repeated times counted and
/// dropped). Throws tcal::InputError naming the source when no line gives an
/// attitude, when an NMEA log has neither `$..ZDA` nor a valid `$..RMC` (no
/// date), or when the CSV header lacks a column. `in` must be seekable (an
/// NMEA log is read twice: a first pass finds its date and whether it has
/// positions).
InsLog read_ins_log(std::istream& in, const std::string& source,
                    const InsLogOptions& options = {});
InsLog read_ins_log(const std::string& path, const InsLogOptions& options = {});

/// One sample of an INS log: an attitude, a position, or both (NovAtel's
/// INSPVA and the CSV rows carry both).
struct InsSample {
  std::int64_t t_utc_ns = 0;
  std::optional<Attitude> attitude;
  std::optional<GeodeticPosition> position;
  bool height_known = true;  ///< as PositionSample::height_known
};

/// An INS log read as a stream, in file order and in constant memory (the
/// reader behind read_ins_log(), and what `tcal sightings` uses on logs of
/// any length). Formats and rules as read_ins_log(); an NMEA log is read
/// once ahead, in the constructor, up to its first GGA fix and its first
/// trustworthy date (the whole log when it has no ZDA or no GGA fix), so
/// that no line waits. `in` must be seekable and outlive the reader.
class InsLogReader {
 public:
  /// With `background`, the log is parsed on a second thread, a few
  /// thousand samples ahead of next() (bounded: memory stays constant):
  /// parsing is half of `tcal sightings`' work.
  InsLogReader(std::istream& in, const std::string& source, bool background = false,
               const InsLogOptions& options = {});
  ~InsLogReader();
  InsLogReader(const InsLogReader&) = delete;
  InsLogReader& operator=(const InsLogReader&) = delete;
  /// The next sample in file order; false at the end. A sample whose time
  /// stamp is far from its neighbours' (judge_time_stamp(), tolerance
  /// max(1 s, 100 × the median interval)) is left out and counted (corrupt:
  /// "time stamp far from its neighbours"), and so is a fix ahead of the
  /// fixes around it (judged by the next kPositionLookahead fixes); a fix
  /// off its neighbours' path (kPositionSpeedBoundMps) loses its position
  /// (corrupt: "position far from its neighbours"; a NovAtel or CSV sample
  /// keeps its attitude). Throws tcal::InputError for an
  /// NMEA log without a date, and when the log runs backwards (confirmed by
  /// the samples after: not in time order), naming the time (and the line,
  /// NovAtel and CSV); and what the background thread threw.
  bool next(InsSample& s);
  /// Source, format and the counts so far (its vectors stay empty; with
  /// `background`, complete once next() returned false).
  const InsLog& summary() const { return summary_; }
  /// Whether the log gives positions (NovAtel and CSV with vehicle columns:
  /// from the format; NMEA: a GGA with a fix anywhere in the log).
  bool has_positions() const { return has_positions_; }

 private:
  struct Pending {
    InsSample sample;
    std::size_t line = 0;  ///< its line, 0 when not known (NMEA)
  };
  /// A fix as the position screen compares them (ECEF, and on the ellipsoid).
  struct Fix {
    std::int64_t t_ns = 0;
    Eigen::Vector3d ecef = Eigen::Vector3d::Zero(), ecef_h0 = Eigen::Vector3d::Zero();
    bool height_known = true;
  };
  /// A sample after the time screen, waiting for the position screen.
  struct Screened {
    InsSample sample;
    bool judged = true;  ///< false for a fix the position screen has not judged yet
    Fix fix;             ///< of sample.position, when it has one
  };
  bool read_more();
  bool next_parsed(Pending& p);
  bool next_timed(InsSample& s);
  bool next_here(InsSample& s);
  void judge_front_fix();
  bool ahead_of_its_kind(const InsSample& s) const;
  void produce();
  void nmea_line(const std::string& line);
  void nmea_parsed(const nmea::ParseResult& sentence);
  void novatel_line(const std::string& line);
  bool read_csv_row();

  std::istream& in_;
  InsLogOptions options_;
  InsLog summary_;
  bool has_positions_ = false, done_ = false;
  std::string line_;
  std::deque<InsSample> ready_;
  std::size_t physical_line_ = 0;
  /// Samples whose time is far from their neighbours' (docs/logs.md "Time
  /// order"): tolerance max(1 s, 100 intervals).
  TimeStampScreen<Pending> screen_{kNsPerS};
  /// The latest attitude and position times kept (ahead_of_its_kind()).
  std::optional<std::int64_t> last_attitude_ns_, last_position_ns_;
  /// The position screen (docs/logs.md "Positions far from their
  /// neighbours"): the samples the time screen kept, in file order, held
  /// until the first fix among them has kPositionLookahead fixes after it.
  std::deque<Screened> screened_;
  std::size_t unjudged_ = 0;  ///< fixes in screened_ not judged yet
  bool timed_done_ = false;
  /// The last two fixes the position screen kept (the latest last).
  std::optional<Fix> kept_fix_, kept_fix_before_;
  std::optional<nmea::UtcDater> dater_;  // NMEA: from the first pass's date
  bool date_from_zda_ = false;           // NMEA: the date source (else RMC)
  std::optional<CsvReader> csv_;
  CsvRow row_;
  std::optional<std::size_t> time_, h_, p_, ro_, la_, lo_, hm_;
  // Background parsing: batches handed over under the lock.
  struct Prefetch;
  std::unique_ptr<Prefetch> bg_;
  std::vector<InsSample> batch_;
  std::size_t batch_pos_ = 0;
};

/// The position screen of InsLogReader (docs/logs.md "Positions far from
/// their neighbours"). A fix is judged against the fix kept before it and
/// the next kPositionLookahead fixes: it is the outlier when, for more than
/// half of the pairs (the fix before, one after), it is farther from both
/// than kPositionSpeedBoundMps × the time between plus twice
/// kPositionNoiseM, and farther from the line through the two than their
/// noise (kPositionNoiseM for each, weighted by how far the line is
/// extrapolated) plus what an acceleration of kPositionAccelBoundMps2 can
/// bend a path from a straight line, ½ a |(t − t₁)(t − t₂)|. Smooth motion
/// at any speed stays within the second bound, so only a jump off the path
/// beyond what a vehicle can drive is dropped.
/// 150 m/s (540 km/h): three times a fast road vehicle's 50 m/s.
inline constexpr double kPositionSpeedBoundMps = 150.0;
/// 30 m: beyond a GNSS fix's error (metres standalone, tens of metres at
/// worst with multipath) and an RTK float-to-fixed jump.
inline constexpr double kPositionNoiseM = 30.0;
/// 50 m/s² (≈ 5 g): a road vehicle brakes or turns at below 10 m/s², an
/// aircraft manoeuvres at 2–4 g.
inline constexpr double kPositionAccelBoundMps2 = 50.0;
inline constexpr std::size_t kPositionLookahead = 8;

/// The error read_ins_log() throws for a log without a usable attitude.
InputError no_attitude(const InsLog& log);

/// The INS state at one time.
struct InsState {
  Attitude attitude;
  Eigen::Vector3d rate_deg_s = Eigen::Vector3d::Zero();  ///< dH/dt, dP/dt, dR/dt
  std::optional<GeodeticPosition> position;              ///< when the log has positions
  bool height_known = true;  ///< false when a bracketing fix had no height
  bool rates_known = true;   ///< false for a log of one attitude epoch (no rate)
};

enum class InsLookup {
  ok,
  outside,       ///< before the first or after the last sample
  attitude_gap,  ///< bracketing attitude samples more than max_gap apart
  position_gap,  ///< bracketing position fixes more than max_position_gap apart
};

struct InsQuery {
  InsLookup status = InsLookup::outside;
  InsState state;
};

/// SLERP of the attitude (and linear interpolation of the position) of a
/// log. Accuracy: exact at the samples (to 1e-12°); between them, the error
/// against the true motion is that of constant-rate rotation over one
/// sample interval, ≈ |ω̇| Δt² / 8 (1e-4° at 10°/s² and 10 ms).
class InsInterpolator {
 public:
  /// `log` must outlive the interpolator. `rate_window_s` = 0 takes the
  /// rates from the two bracketing samples (SPEC 5.1); a wider window takes
  /// them from the samples at or beyond t ∓ window/2 (stopping at gaps),
  /// which divides the quantization noise of coarse logs by the number of
  /// intervals (NMEA $PASHR's 0.01° at 100 Hz: ±1°/s from adjacent samples,
  /// ±0.1°/s over 0.1 s) at the cost of a smoothing bias ≈ |ω⃛| w²/24.
  explicit InsInterpolator(const InsLog& log, double max_gap_s = 0.1,
                           double max_position_gap_s = 1.0, double rate_window_s = 0.0);
  /// The state at UTC time `t_utc_ns`.
  InsQuery at(std::int64_t t_utc_ns) const;

 private:
  const InsLog& log_;
  std::int64_t max_gap_ns_, max_position_gap_ns_, rate_half_window_ns_;
};

/// InsInterpolator over a stream: the same states, keeping only the
/// samples of the last kRetentionS seconds before the latest query (and
/// what the rate window and the gaps need), so a log of any length takes
/// constant memory. A query may go back in time by up to kRetentionS
/// (turntable rows a little out of order); further back it throws
/// std::invalid_argument (check can_query()). INS samples not later than
/// the one before them are skipped and counted (`ignored`: "attitude:
/// repeated or out-of-order time stamp").
class InsStreamInterpolator {
 public:
  explicit InsStreamInterpolator(InsLogReader& reader, double max_gap_s = 0.1,
                                 double max_position_gap_s = 1.0, double rate_window_s = 0.0);
  static constexpr double kRetentionS = 2.0;
  InsQuery at(std::int64_t t_utc_ns);
  /// Whether `t_utc_ns` is not further back than kRetentionS before the latest query.
  bool can_query(std::int64_t t_utc_ns) const;
  /// Reads the rest of the log (so that its counts are complete) and
  /// returns the summary, with the number of attitude and position samples
  /// in `attitude_samples`, `position_samples`. When reading throws, the
  /// counts up to there are in summary() (for a summary beside the error).
  const InsLog& finish();
  const InsLog& summary() const { return summary_; }
  std::size_t attitude_samples() const { return n_att_; }
  std::size_t position_samples() const { return n_pos_; }
  /// Times of the first and the last attitude sample (after finish()).
  std::int64_t first_attitude_ns() const { return first_att_; }
  std::int64_t last_attitude_ns() const { return last_att_; }
  /// The most samples (attitude and position) the window has held at once:
  /// bounded by the retention whatever the queries (constant memory).
  std::size_t peak_window_samples() const { return peak_; }

 private:
  void fill_to(std::int64_t t);
  void trim();
  /// Counts `s`, skipping a sample not later than the last one of its kind,
  /// and with `keep` adds it to the window.
  void take(const InsSample& s, bool keep);
  InsLogReader& reader_;
  std::int64_t max_gap_ns_, max_position_gap_ns_, rate_half_window_ns_, retention_ns_;
  std::deque<AttitudeSample> att_;
  std::deque<PositionSample> pos_;
  bool eof_ = false;
  std::int64_t last_query_ = std::numeric_limits<std::int64_t>::min();
  std::size_t n_att_ = 0, n_pos_ = 0, peak_ = 0;
  std::int64_t first_att_ = 0, last_att_ = 0;
  std::int64_t last_pos_ = std::numeric_limits<std::int64_t>::min();
  std::map<std::string, std::size_t> skipped_;
  InsLog summary_;
};

/// SLERP between two attitudes at fraction `f` in [0, 1] (0 gives `a`):
/// `T_n_i` of both (eq. 7), quaternion SLERP along the shorter arc, back to
/// (H, P, R) with eq. 3; heading in [0, 360).
Attitude slerp_attitude(const Attitude& a, const Attitude& b, double f);

}  // namespace tcal
