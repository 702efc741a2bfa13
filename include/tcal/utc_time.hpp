#pragma once
/// @file utc_time.hpp
/// UTC time stamps of the logs (SPEC 5.1): ISO 8601 text, civil dates, and
/// GPS week/seconds → UTC with ERFA's leap seconds (eraDat).
///
/// Conventions: a time is an integer count (`std::int64_t`, suffix `_ns`)
/// of nanoseconds on one continuous scale that counts every SI second,
/// leap seconds included: t = TAI − A, A = TAI − UTC after the latest leap
/// second ERFA's eraDat knows (37 s since 2017-01-01), expressed as "ns
/// since 1970-01-01T00:00:00". So:
///  * from the latest leap second on (all of 2017-01-01 … today), t is
///    exactly POSIX time (UTC ns since 1970, 86400 s a day): the ordinary
///    days_from_civil(…) × 86400 s + second of day arithmetic holds;
///  * a leap second has its own instants: 2016-12-31T23:59:60.5 is
///    0.5 s after 23:59:60.0 and 0.5 s before 2017-01-01T00:00:00, so rows
///    and INS samples in and after it keep their order and their spacing,
///    and interpolation across it is right (no fold, no smear);
///  * before the latest leap second, t = POSIX − (A − (TAI − UTC then)) s,
///    e.g. 2016 times are 1 s below their POSIX value. Compose a time from a
///    date and a second of day with utc_ns_from_civil() (never with
///    days × 86400 by hand), and convert GPS time with gps_to_unix_utc_ns():
///    on this scale GPS → t is a constant offset, GPS − (A − 19 s).
///    An NMEA time of day 235960.xx (the leap second) is second of day
///    86400 + 0.xx of its date: utc_ns_from_civil(y, m, d, 86400.xx s)
///    gives its own instant (and refuses it on a day without one).
/// These integers stay inside a run (files carry ISO 8601 text), so a new
/// leap second in a future ERFA moves A without changing any file.
/// Integers, because a double of seconds since 1970 resolves only 2.4e-7 s
/// today, which would show as 2e-6° in an attitude interpolated at 10°/s.
/// Range: int64 ns reach ±292 years around 1970; dates outside the years
/// kMinYear..kMaxYear are refused (no overflow).
#include <algorithm>
#include <array>
#include <cstddef>
#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

namespace tcal {

/// Days from 1970-01-01 to the civil (proleptic Gregorian) date y-m-d, by
/// ERFA's eraCal2jd (years from −4799 on; a day past the month's end counts
/// on into the next month, 2026-02-30 is 2026-03-02; a month outside 1..12
/// gives 0).
std::int64_t days_from_civil(int year, int month, int day);

/// The date of a day count since 1970-01-01 (ERFA's eraJd2cal, the inverse
/// of days_from_civil()).
void civil_from_days(std::int64_t days, int& year, int& month, int& day);

/// Days in a month of the Gregorian calendar (`month` 1..12), by ERFA's calendar.
int days_in_month(int year, int month);

inline constexpr int kMinYear = 1970, kMaxYear = 2261;

/// "outside the years 1970..2261", for the readers' counts and messages.
std::string years_outside_text();

/// The time (see the conventions above) of `ns_of_day` nanoseconds after
/// 00:00:00 UTC of year-month-day. `ns_of_day` may reach 86401 s on a day
/// that ends with a leap second (23:59:60.x is 86400 s + x); nullopt when
/// the date is not one or lies outside kMinYear..kMaxYear, or `ns_of_day`
/// is negative or beyond the day's length.
std::optional<std::int64_t> utc_ns_from_civil(int year, int month, int day, std::int64_t ns_of_day);

/// TAI − UTC in whole seconds on the UTC day year-month-day: ERFA's eraDat,
/// the one leap-second table (37 s since 2017-01-01). Before 1972 UTC had no
/// leap seconds but a drifting offset, which tcal does not model: 10 s, the
/// value of 1972-01-01. Beyond ERFA's table (a "dubious year"), its last value.
int tai_minus_utc_s(int year, int month, int day);

/// Seconds in the UTC day year-month-day: 86401 when it ends with a leap
/// second (ERFA's eraDat), else 86400.
int utc_day_length_s(int year, int month, int day);

/// @name The one grammar of a UTC time in tcal's inputs
/// Every time stamp tcal reads (the logs' `time_utc`, the sightings'
/// `time_utc`, `night_start_utc`, `--at`) is ISO 8601 extended format
/// (RFC 3339 profile, with ISO's relaxations a user writes by hand):
///
///     [blanks] YYYY-MM-DD (T | t | space) hh:mm[:ss[(. | ,)digits]] [zone] [blanks]
///     zone := Z | z | (+ | -) 00[[:]00]
///
///  * seconds are optional (`21:30` is 21:30:00); a fraction only after
///    seconds, with at least one digit, any number of them;
///  * no zone means UTC; a zone must be a zero offset: `Z`, `+00:00`,
///    `+0000`, `+00`, and `-00:00` (RFC 3339 §4.3: "the time is in UTC, the
///    local offset is unknown" — the time is what tcal reads, so it is
///    accepted). Other offsets are refused, not converted: the columns are
///    UTC by contract, and a local time in a log is a mistake to name;
///  * a real date of the proleptic Gregorian calendar, years
///    kMinYear..kMaxYear (the integer time scale above), `hh` 00..23, `mm`
///    00..59, `ss` 00..60 with 60 only in the last minute of a day that ends
///    with a leap second (ERFA's eraDat); `24:00` is refused;
///  * refused: the basic format (`20240301T213005`), week and ordinal dates,
///    reduced dates (`2024-03-01`), decimal minutes (`21:30.5`), anything
///    after the zone.
/// @{

/// The fields of a time stamp of the grammar above, checked.
struct Iso8601Time {
  int year = 0, month = 0, day = 0, hour = 0, minute = 0, second = 0;
  /// The digits of the fraction of the second (after `.` or `,`); empty when none.
  std::string_view fraction;
};

/// Why a text is not a time of the grammar above.
struct Iso8601Error {
  std::string what;                ///< what is wrong, e.g. "bad month 13"
  std::size_t at = 0;              ///< where: the 1-based character of the text
  bool year_out_of_range = false;  ///< a well-formed time of a year outside kMinYear..kMaxYear
  /// "time 'TEXT': WHAT at character AT (expected ISO 8601 UTC, e.g.
  /// 2026-03-01T21:30:05.25Z)", the message every reader gives (behind its
  /// own file:line:column).
  std::string message(std::string_view text) const;
};

/// Parses `text` by the grammar above. nullopt when it is not such a time;
/// then `*error`, when given, tells what and where. The fields view `text`.
std::optional<Iso8601Time> parse_iso8601(std::string_view text, Iso8601Error* error = nullptr);

/// parse_iso8601() on tcal's integer time scale (see the conventions above):
/// nullopt when the text is not a time; then `*out_of_range`, when given,
/// tells whether it was a well-formed time of a year outside
/// kMinYear..kMaxYear. Fractions beyond 9 digits are rounded to the
/// nanosecond (by the 10th digit).
std::optional<std::int64_t> parse_iso8601_utc(std::string_view text, bool* out_of_range = nullptr);

/// parse_iso8601_utc() that throws tcal::InputError with
/// Iso8601Error::message() when the text is not a time.
std::int64_t parse_iso8601_utc_ns(std::string_view text);
/// @}

/// Formats as `YYYY-MM-DDThh:mm:ss.ffffffZ` with `decimals` digits (0..9)
/// after the point, rounded to that digit; the instants of a leap second
/// as `23:59:60.…` (the inverse of parse_iso8601_utc()).
std::string format_iso8601_utc(std::int64_t unix_ns, int decimals = 6);

/// The present UTC to the whole second, `YYYY-MM-DDThh:mm:ssZ` (the time
/// stamps of written files).
std::string utc_now_iso8601();

inline constexpr std::int64_t kNsPerS = 1'000'000'000;
/// Nanoseconds → seconds as a double (for differences and rates).
inline constexpr double ns_to_s(std::int64_t ns) {
  return static_cast<double>(ns) * 1e-9;
}

/// GPS − UTC in whole seconds at a GPS time (nanoseconds since 1970-01-01
/// on the GPS scale, i.e. POSIX UTC + offset): 0 at the GPS epoch
/// 1980-01-06, +1 per leap second (TAI − UTC − 19 s of ERFA's eraDat), 18 s
/// since 2017-01-01.
int gps_minus_utc_s(std::int64_t gps_unix_ns);

/// GPS week (full, not modulo 1024) and seconds of the week → the time of
/// the conventions above (seconds of week rounded to the nanosecond): GPS
/// time is continuous, so this is GPS − (A − 19 s), right during and after
/// a leap second (IS-GPS-200 §20.3.3.5.2.4: UTC = GPS time − ΔtLS, with the
/// inserted second its own instants). GPS time 0 is 1980-01-06T00:00:00 UTC.
std::int64_t gps_to_unix_utc_ns(int week, double seconds_of_week);

/// The inverse of gps_to_unix_utc_ns(): GPS time of `t_ns` as nanoseconds
/// since 1980-01-06T00:00:00 GPS (weeks × 604800 s + seconds of week).
std::int64_t gps_ns_since_gps_epoch(std::int64_t t_ns);

/// What TimeStampScreen decides of one time stamp.
enum class TimeVerdict {
  keep,       ///< near the stream's time, or a jump the next stamps confirm (a gap)
  outlier,    ///< far from the stream's time and not confirmed: one bad stamp
  backwards,  ///< far behind the stream's latest time and confirmed: the stream goes back
};

/// The rule of docs/logs.md "Time order", on the time stamps of a log in
/// file order: a stamp is judged against its neighbours, not against the
/// first one. With `latest` the latest stamp kept so far (none at the
/// start), `next` the following `n_next` stamps (fewer at the end of the
/// log) and `limit_ns` the tolerance: keep when |t − latest| ≤ limit;
/// otherwise the stamps after it must confirm t (more than half of them
/// within the limit of t), else it is an outlier; a confirmed t ahead of
/// `latest` is a gap (keep), a confirmed t behind it means the log runs
/// backwards (not in time order).
TimeVerdict judge_time_stamp(const std::optional<std::int64_t>& latest, std::int64_t t,
                             const std::int64_t* next, std::size_t n_next, std::int64_t limit_ns);

/// max(min_limit_ns, 100 × median of `intervals[0..n)`) (TimeStampScreen).
std::int64_t time_screen_limit(std::int64_t min_limit_ns, const std::int64_t* intervals,
                               std::size_t n);

/// judge_time_stamp() over a stream, in constant memory: items wait in a
/// look-ahead of kLookahead stamps; the tolerance is max(`min_limit_ns`,
/// 100 × the median of the last 15 positive intervals kept — of the
/// look-ahead's, before any is kept), so it scales with the log's own rate.
template <class T>
class TimeStampScreen {
 public:
  static constexpr std::size_t kLookahead = 8;
  explicit TimeStampScreen(std::int64_t min_limit_ns) : min_limit_ns_(min_limit_ns) {}
  /// Whether the oldest waiting item can be judged (a full look-ahead).
  bool ready() const { return pending_.size() > kLookahead; }
  bool empty() const { return pending_.empty(); }
  void push(std::int64_t t, T item) { pending_.emplace_back(t, std::move(item)); }
  /// Judges and removes the oldest waiting item into `t`, `item` (at the
  /// end of the stream, call it until empty(): the look-ahead is shorter).
  TimeVerdict pop(std::int64_t& t, T& item) {
    std::array<std::int64_t, kLookahead> next{};
    std::size_t n = 0;
    for (std::size_t k = 1; k < pending_.size() && n < kLookahead; ++k)
      next[n++] = pending_[k].first;
    t = pending_.front().first;
    item = std::move(pending_.front().second);
    pending_.pop_front();
    // Before any interval is known (the log's first stamps) the tolerance
    // comes from the look-ahead's own intervals: at 1 Hz the floor alone
    // would leave the first stamp unconfirmed by the stamps after it.
    std::int64_t limit = limit_ns();
    if (n_intervals_ == 0) {
      std::array<std::int64_t, kLookahead> steps{};
      std::size_t m = 0;
      std::int64_t prev = t;
      for (std::size_t k = 0; k < n; prev = next[k++])
        if (next[k] > prev) steps[m++] = next[k] - prev;
      limit = time_screen_limit(min_limit_ns_, steps.data(), m);
    }
    const TimeVerdict v = judge_time_stamp(latest_, t, next.data(), n, limit);
    if (v == TimeVerdict::keep) {
      undo_ = Undo{latest_, n_intervals_, intervals_[n_intervals_ % intervals_.size()], limit_};
      if (latest_ && t > *latest_) {
        intervals_[n_intervals_++ % intervals_.size()] = t - *latest_;
        // The median of the window, every 16th interval (and for the first
        // ones): a tolerance of 100 intervals does not need it per stamp,
        // and a median per stamp was 2 % of `tcal sightings`.
        if (n_intervals_ <= intervals_.size() || n_intervals_ % 16 == 0)
          limit_ = time_screen_limit(min_limit_ns_, intervals_.data(),
                                     std::min(n_intervals_, intervals_.size()));
      }
      if (!latest_ || t > *latest_) latest_ = t;
    }
    return v;
  }
  /// Undoes what the last pop() that returned keep did to the screen (its
  /// latest time and its intervals), for an item the reader's own check
  /// then dropped (an outlier of its kind): the stamps after it are judged
  /// as if it had never been kept. Only right once, directly after that pop().
  void retract() {
    latest_ = undo_.latest;
    if (n_intervals_ != undo_.n_intervals) {
      n_intervals_ = undo_.n_intervals;
      intervals_[n_intervals_ % intervals_.size()] = undo_.slot;
      limit_ = undo_.limit;
    }
  }
  /// The latest time kept.
  const std::optional<std::int64_t>& latest() const { return latest_; }
  /// The items waiting, oldest first (after pop(): the look-ahead of the
  /// item it returned), for a reader's own check of what it keeps.
  const std::deque<std::pair<std::int64_t, T>>& waiting() const { return pending_; }
  std::int64_t limit_ns() const;

 private:
  std::int64_t min_limit_ns_;
  std::deque<std::pair<std::int64_t, T>> pending_;
  std::optional<std::int64_t> latest_;
  std::array<std::int64_t, 15> intervals_{};
  std::size_t n_intervals_ = 0;
  std::int64_t limit_ = 0;  // time_screen_limit() of the window, refreshed
  struct Undo {
    std::optional<std::int64_t> latest;
    std::size_t n_intervals = 0;
    std::int64_t slot = 0, limit = 0;
  } undo_;  // the state before the last keep (retract())
};

template <class T>
std::int64_t TimeStampScreen<T>::limit_ns() const {
  return n_intervals_ == 0 ? min_limit_ns_ : limit_;
}

}  // namespace tcal
