#pragma once
/// @file nmea.hpp
/// NMEA 0183 sentences of an INS log (SPEC 5.1): `$PASHR` attitude,
/// `$GPGGA`/`$GNGGA` position, `$GPZDA` date, `$GPHDT` heading.
///
/// Where the formats are defined:
///  * Framing and checksum: NMEA 0183 v4.11 §5.2–5.3: `$` address `,` fields
///    `*hh` CR LF, hh the two hex digits of the XOR of every byte between `$`
///    and `*` (exclusive). GGA (§6.3, "Global Positioning System Fix Data"),
///    ZDA ("Time & Date"), HDT ("Heading, True") are NMEA-approved sentences;
///    their field lists are also in the NovAtel OEM7 Commands and Logs
///    Reference Manual (logs GPGGA, GPZDA, GPHDT).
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
  std::optional<int> ins_status;   ///< 0 before INS alignment, 1 after (NovAtel)
};

/// `$GPGGA` / `$GNGGA`: position fix.
struct Gga {
  double time_of_day_s = 0.0;
  double lat_deg = 0.0, lon_deg = 0.0;
  int quality = 0;                  ///< 0 = fix not valid
  double altitude_m = 0.0;          ///< above mean sea level
  double geoid_separation_m = 0.0;  ///< geoid above the WGS84 ellipsoid
  double ellipsoidal_height_m() const { return altitude_m + geoid_separation_m; }
};

/// `$GPZDA` (or `$GNZDA`): UTC time and date.
struct Zda {
  double time_of_day_s = 0.0;
  int year = 0, month = 0, day = 0;
};

/// `$GPHDT` (or `$GNHDT`, `$HEHDT`): true heading, no time stamp.
struct Hdt {
  double heading_deg = 0.0;
};

using Sentence = std::variant<Pashr, Gga, Zda, Hdt>;

/// What a line turned out to be.
enum class Status {
  ok,           ///< a supported sentence, checksum right, fields valid
  unsupported,  ///< a well-formed sentence of another type (e.g. $GPRMC)
  corrupt,      ///< not a sentence, no or bad checksum, or bad fields
};

struct ParseResult {
  Status status = Status::corrupt;
  std::string type;     ///< sentence address without talker for known types
                        ///< ("PASHR", "GGA", "ZDA", "HDT"), else the address
  std::string problem;  ///< for corrupt lines: why ("bad checksum", …)
  std::optional<Sentence> sentence;
};

/// Parses one line (trailing CR/LF and blanks allowed). Never throws.
ParseResult parse_sentence(std::string_view line);

/// One timed line for date assignment: its time of day, and the date when
/// the line is a ZDA.
struct TimeOfDayStamp {
  double time_of_day_s = 0.0;
  std::optional<Zda> zda;
};

/// UTC (nanoseconds since 1970, utc_time.hpp) of each stamp by the date rules of SPEC 5.1:
/// a ZDA sets the date; each later line takes the current date, advanced by
/// one day when its time of day falls by more than 12 h from the previous
/// line's (midnight passed); lines before the first ZDA take its date, the
/// day before when their time of day is later than that ZDA's. Returns
/// nullopt when there is no ZDA (the date is unknown).
std::optional<std::vector<std::int64_t>> assign_utc(const std::vector<TimeOfDayStamp>& stamps);

/// assign_utc() one line at a time, for logs read as a stream: the lines
/// before the first ZDA wait (their date comes from it), every later line
/// is dated as it comes.
class UtcDater {
 public:
  /// Feeds the next timed line; appends to `dated` the UTC of every line
  /// whose date is now known, in line order.
  void push(const TimeOfDayStamp& s, std::vector<std::int64_t>& dated);
  bool has_date() const { return dated_; }
  /// Lines waiting for the first ZDA.
  std::size_t waiting() const { return waiting_.size(); }

 private:
  bool dated_ = false;
  std::vector<double> waiting_;  // times of day before the first ZDA
  std::int64_t day_start_ = 0;
  double prev_tod_ = 0.0;
};

}  // namespace tcal::nmea
