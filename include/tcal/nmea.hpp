#pragma once
/// @file nmea.hpp
/// NMEA 0183 sentences of an INS log (SPEC 5.1): `$PASHR` attitude,
/// `$..GGA` position, `$..ZDA` and `$..RMC` date, `$..HDT` heading, from any
/// talker (`$GP`, `$GN`, `$GL`, `$GA`, `$GB`, `$IN`, `$HE`, …).
///
/// Where the formats are defined:
///  * Framing and checksum: NMEA 0183 v4.11 §5.2–5.3: `$` address `,` fields
///    `*hh` CR LF, hh the two hex digits of the XOR of every byte between `$`
///    and `*` (exclusive); nothing may follow `*hh`. The address is a
///    two-letter talker and a three-letter type for approved sentences, `P`
///    and a maker's code for proprietary ones. A null field (nothing between
///    two commas) means "no data" (§5.2.3), which is not an error: such a
///    sentence is `no_data`, never `corrupt`. GGA (§6.3, "Global Positioning
///    System Fix Data"), RMC ("Recommended Minimum Specific GNSS Data"), ZDA
///    ("Time & Date"), HDT ("Heading, True") are NMEA-approved sentences;
///    their field lists are also in the NovAtel OEM7 Commands and Logs
///    Reference Manual (logs GPGGA, GPRMC, GPZDA, GPHDT). RMC has 12 fields
///    up to NMEA 2.2, a mode indicator from 2.3 and a navigational status
///    from 4.1; all three forms are read.
///  * `$PASHR` is proprietary (originally Ashtech/Thales). NovAtel OEM7 /
///    SPAN defines the form read here (log PASHR, "NMEA inertial attitude
///    data"): `$PASHR,hhmmss.ss,HHH.HH,T,RRR.RR,PPP.PP,heave,rr.rrr,pp.ppp,
///    hh.hhh,Q,S*cc`; ArduPilot writes the same fields
///    (libraries/AP_NMEA_Output/AP_NMEA_Output.cpp, `%c%.2f` signed roll and
///    pitch).
///
/// Conventions: angles in degrees; roll right side down positive and pitch
/// nose up positive, heading true and clockwise from north — exactly SPEC
/// section 1, so no sign changes (NovAtel: "Roll: ± is always displayed";
/// ArduPilot writes its AHRS roll, right wing down positive, and pitch, nose
/// up positive). Times of day are seconds after 00:00:00 UTC. Latitude north
/// and longitude east positive (WGS84); GGA altitude is above mean sea level
/// (the geoid), and the ellipsoidal height is altitude + geoid separation
/// (GGA field 11, "geoidal separation", geoid above ellipsoid positive).
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

namespace tcal::nmea {

/// NMEA 0183 checksum: XOR of the bytes of `body` (the text between `$` and
/// `*`).
std::uint8_t checksum(std::string_view body);

/// `$PASHR`: INS attitude.
struct Pashr {
  double time_of_day_s = 0.0;
  double heading_deg = 0.0;  ///< true heading, clockwise from north
  double roll_deg = 0.0;     ///< right side down positive
  double pitch_deg = 0.0;    ///< nose up positive
  std::optional<double> heave_m;
  std::optional<double> roll_sigma_deg, pitch_sigma_deg, heading_sigma_deg;
  std::optional<int> gps_quality;  ///< 0 no fix, 1 fix, 2 differential (NovAtel)
  /// The INS status flag as written. Makers define it differently: NovAtel
  /// 0 = before alignment, 1 = aligned; Trimble 0 = GPS only … 4 = full
  /// solution; OxTS-style writers leave 0. Which values mean "aligned" is
  /// the reader's choice (PashrStatusFilter).
  std::optional<int> ins_status;
};

/// `$..GGA`: position fix (any talker: `$GP`, `$GN`, `$IN`, …).
struct Gga {
  double time_of_day_s = 0.0;
  double lat_deg = 0.0, lon_deg = 0.0;
  int quality = 0;                           ///< 0 = fix not valid
  std::optional<double> altitude_m;          ///< above mean sea level (null field: none)
  std::optional<double> geoid_separation_m;  ///< geoid above the WGS84 ellipsoid (null: none)
  /// altitude + geoid separation; none when either is a null field (the
  /// height is then unknown: a receiver that leaves the separation empty
  /// gives no way to tell its altitude's datum, and the geoid differs from
  /// the ellipsoid by up to ±100 m).
  std::optional<double> ellipsoidal_height_m() const {
    if (!altitude_m || !geoid_separation_m) return std::nullopt;
    return *altitude_m + *geoid_separation_m;
  }
};

/// A UTC date and time of day, as `$..ZDA` gives it.
struct Zda {
  double time_of_day_s = 0.0;
  int year = 0, month = 0, day = 0;
};

/// `$..RMC` ("Recommended Minimum Specific GNSS Data"): time, the status
/// (A valid, V warning) and the date ddmmyy. Only the date is used: the
/// position has no height (GGA gives it). Two-digit years 80–99 are
/// 1980–1999, 00–79 are 2000–2079 (the GPS era, as gpsd reads them).
struct Rmc {
  Zda date;           ///< time of day and date
  bool valid = true;  ///< status A (and mode indicator not N)
};

/// `$..HDT`: true heading, no time stamp.
struct Hdt {
  double heading_deg = 0.0;
};

using Sentence = std::variant<Pashr, Gga, Zda, Hdt, Rmc>;

/// What a line turned out to be.
enum class Status {
  ok,           ///< a supported sentence, checksum right, fields valid
  no_data,      ///< a supported sentence, checksum right, whose data fields are null
                ///< (NMEA's empty fields: "no data", e.g. a GGA without a fix, `$GPHDT,,T`)
  unsupported,  ///< a well-formed sentence of another type (e.g. $GPGSV)
  corrupt,      ///< not a sentence, no or bad checksum, or bad fields
};

struct ParseResult {
  Status status = Status::corrupt;
  std::string type;     ///< sentence type without talker for known types
                        ///< ("PASHR", "GGA", "ZDA", "HDT", "RMC"), else the address
  std::string problem;  ///< corrupt: why ("bad checksum", …); no_data: which data are null
  std::optional<Sentence> sentence;
};

/// Parses one line (trailing CR/LF and blanks allowed). Never throws.
/// Numbers follow number.hpp's one syntax (no "+-0.5", no hexadecimal).
ParseResult parse_sentence(std::string_view line);

/// The next sentence of what one read line holds. A raw capture's line may
/// hold several sentences (a CR-only line end, sentences run together) and
/// bytes before them (serial noise, a byte-order mark): a sentence runs from
/// `$` or `!` to a CR or LF, or to a `$`/`!` right after its `*hh`. Sets
/// `junk` to the bytes skipped before the sentence, advances `rest` past it,
/// and returns it; returns empty (and `junk` = all of `rest`) when no
/// sentence starts in `rest`.
std::string_view next_sentence(std::string_view& rest, std::string_view& junk);

/// Whether skipped bytes hold text (anything but blanks, control bytes and
/// a UTF-8 byte-order mark): such junk is a corrupt line of its own.
bool junk_is_text(std::string_view junk);

/// A timed line for date assignment: its time of day, and the date when
/// the line is a date sentence of the log's date source.
struct TimeOfDayStamp {
  double time_of_day_s = 0.0;
  std::optional<Zda> date;
};

/// Days × 86400 s + the time of day, in ns: the civil count dates are
/// compared by (leap seconds not counted; tcal's time scale is
/// utc_ns_from_civil()'s, utc_time.hpp).
std::int64_t civil_ns(const Zda& d);

/// Whether two date sentences agree: their instants are within 12 h of each
/// other (both times of day are trusted; a wrong date is a whole number of
/// days off).
bool dates_agree(const Zda& a, const Zda& b);

/// Finds a log's first trustworthy date from its date sentences in file
/// order: the first one that the next one agrees with (a single wrong date
/// — a wrong year, a GPS week rollover — is not taken); when no pair among
/// the first kMaxCandidates agrees, the first one; a log with one date
/// sentence takes it.
class DateAnchorFinder {
 public:
  static constexpr int kMaxCandidates = 5;
  /// Feeds the next date sentence; true once the anchor is decided.
  bool push(const Zda& d);
  /// The anchor so far (after the last push, or at the end of the log).
  std::optional<Zda> anchor() const;
  /// Date sentences passed over before the anchor (they disagreed with the next one).
  int rejected() const { return anchor_index_ > 0 ? anchor_index_ : 0; }

 private:
  std::vector<Zda> seen_;
  int anchor_index_ = -1;
};

/// UTC of each line of an NMEA log from its time of day (SPEC 5.1), given
/// the log's first trustworthy date (the anchor, found ahead by a first
/// pass, so no line waits): each line is dated to the instant nearest
/// (within 12 h either way) to the line before it, the first to the anchor;
/// a line more than 1 h from the one before is a jump, followed only when
/// the next line confirms it (so one wild time of day moves nothing).
/// So lines before the first date take its date, the day before only when
/// their time of day is more than 12 h later than its own; a time of day
/// that falls by more than 12 h has passed midnight; a line 55 s before a
/// date line is on its day. A date sentence that agrees with the date so
/// found confirms it; one that does not (a wrong year, a week rollover) is
/// rejected and counted, unless kConfirmations date sentences in a row over
/// at least kConfirmationSpanNs agree with it (the log's date really
/// changed: the date is taken from there).
class UtcDater {
 public:
  /// Date lines in a row that must agree on another date for the log's
  /// date to change.
  static constexpr int kConfirmations = 3;
  /// ... over at least this span of the log (a receiver late with its date
  /// after midnight is so for a second or two, at any rate of date lines).
  static constexpr std::int64_t kConfirmationSpanNs = 60'000'000'000;
  explicit UtcDater(const Zda& anchor);
  enum class DateVerdict { none, agrees, rejected, changed };
  /// The time of the line `s` on tcal's time scale (utc_time.hpp: a
  /// 23:59:60.x has its own instant); nullopt when it does not exist (second
  /// 60 of a day without a leap second, a year outside kMinYear..kMaxYear).
  /// `verdict` says what became of its date.
  std::optional<std::int64_t> push(const TimeOfDayStamp& s, DateVerdict* verdict = nullptr);
  /// Days between a rejected date and the running date (its sign: later).
  std::int64_t last_rejected_days() const { return rejected_days_; }
  /// The instant a time of day has, nearest to the reference (no state changes).
  std::int64_t date_time_of_day(double time_of_day_s) const;

 private:
  std::int64_t ref_ns_ = 0;
  std::optional<std::int64_t> jump_;  // a line more than 1 h from the reference, unconfirmed
  // The day of the last line: its midnight on tcal's scale and its length.
  std::int64_t day_ = -(std::int64_t{1} << 62);
  std::optional<std::int64_t> midnight_;
  std::int64_t day_length_ns_ = 0;
  std::optional<Zda> pending_;  // a rejected date waiting for confirmation
  int pending_count_ = 0;       // date lines in a row that agree with it
  std::int64_t pending_since_ = 0;  // civil_ns() of the first of them
  std::int64_t rejected_days_ = 0;
};

/// assign_utc() of a whole log held in memory: the anchor from its date
/// lines, then UtcDater over every line. nullopt when no line has a date.
std::optional<std::vector<std::optional<std::int64_t>>> assign_utc(
    const std::vector<TimeOfDayStamp>& stamps);

/// Which `$PASHR` INS status values mean an aligned INS (`--pashr-status`).
struct PashrStatusFilter {
  bool any = false;              ///< every value (and none) accepted
  std::vector<int> accepted{1};  ///< NovAtel: 1 = aligned, 0 = not yet
  /// Parses "any", "novatel" (= 1), "trimble" (= 1..4), or a comma list of
  /// integers; throws std::invalid_argument with the reason.
  static PashrStatusFilter parse(std::string_view spec);
  /// A sentence without the field (fewer fields) is accepted.
  bool accepts(std::optional<int> status) const;
};

}  // namespace tcal::nmea
