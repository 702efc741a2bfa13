#include "tcal/utc_time.hpp"

#include <erfa.h>

#include <algorithm>
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iterator>
#include <limits>
#include <vector>

#include "tcal/error.hpp"

namespace tcal {

namespace {
// MJD of 1970-01-01: ERFA's dates are Julian Dates 2400000.5 + MJD.
constexpr std::int64_t kMjd1970 = 40587;
}  // namespace

std::int64_t days_from_civil(int year, int month, int day) {
  double djm0 = 0, mjd = 0;
  // ERFA computes the day count even when it flags the day (status -3, e.g.
  // 2026-02-30 is 2026-03-02), as Hinnant's formula did; a year before −4799
  // or a month outside 1..12 (status −1, −2) leaves it unset: 0 then, never
  // met (callers check dates first).
  const int status = eraCal2jd(year, month, day, &djm0, &mjd);
  if (status == -1 || status == -2) return 0;
  return static_cast<std::int64_t>(mjd) - kMjd1970;
}

void civil_from_days(std::int64_t days, int& year, int& month, int& day) {
  year = 1970, month = 1, day = 1;  // outside ERFA's range (−4713 … 2.7e6 years): unset
  double fd = 0;
  eraJd2cal(2400000.5, static_cast<double>(days + kMjd1970), &year, &month, &day, &fd);
}

int days_in_month(int y, int m) {
  return static_cast<int>(m == 12 ? days_from_civil(y + 1, 1, 1) - days_from_civil(y, 12, 1)
                                  : days_from_civil(y, m + 1, 1) - days_from_civil(y, m, 1));
}

std::string years_outside_text() {
  return "outside the years " + std::to_string(kMinYear) + ".." + std::to_string(kMaxYear);
}

namespace {

bool digits(std::string_view s, std::size_t at, std::size_t n, int& out) {
  if (at + n > s.size()) return false;
  out = 0;
  for (std::size_t k = at; k < at + n; ++k) {
    if (s[k] < '0' || s[k] > '9') return false;
    out = out * 10 + (s[k] - '0');
  }
  return true;
}

// TAI − UTC in whole seconds on the UTC day `day` (days since 1970), ERFA's
// eraDat: the one leap-second table (update liberfa, not tcal). Before 1972
// UTC had no leap seconds but a drifting offset, which tcal does not model:
// 10 s, the value of 1972-01-01.
int tai_utc(int y, int m, int d) {
  if (y < 1972) return 10;
  double dat = 0;
  eraDat(y, m, d, 0.0, &dat);  // status 1 ("dubious year") still gives the last value
  return static_cast<int>(std::lround(dat));
}

int tai_utc_on_day(std::int64_t day) {
  int y = 0, m = 0, d = 0;
  civil_from_days(day, y, m, d);
  return tai_utc(y, m, d);
}

// A: TAI − UTC after the latest leap second (the scale's anchor,
// utc_time.hpp): eraDat's value at the end of the years tcal takes.
int anchor_s() {
  static const int a = tai_utc_on_day(days_from_civil(kMaxYear, 12, 31));
  return a;
}

// The start of UTC day `day` on the scale, in seconds.
std::int64_t day_start_s(std::int64_t day) {
  return day * 86400 + tai_utc_on_day(day) - anchor_s();
}

}  // namespace

int tai_minus_utc_s(int year, int month, int day) {
  return tai_utc(year, month, day);
}

int utc_day_length_s(int year, int month, int day) {
  const std::int64_t d = days_from_civil(year, month, day);
  return 86400 + tai_utc_on_day(d + 1) - tai_utc_on_day(d);
}

std::optional<std::int64_t> utc_ns_from_civil(int year, int month, int day,
                                              std::int64_t ns_of_day) {
  double djm0 = 0, mjd = 0;
  // eraCal2jd's status 0: a date of the Gregorian calendar.
  if (year < kMinYear || year > kMaxYear || ns_of_day < 0 ||
      eraCal2jd(year, month, day, &djm0, &mjd) != 0)
    return std::nullopt;
  const std::int64_t d = static_cast<std::int64_t>(mjd) - kMjd1970;
  const int dat = tai_utc(year, month, day);
  // The day's length only where it matters (a leap second at its end; a
  // negative one would end it at 86399 s): one eraDat per call otherwise.
  if (ns_of_day >= 86399 * kNsPerS && ns_of_day >= (86400 + tai_utc_on_day(d + 1) - dat) * kNsPerS)
    return std::nullopt;
  return (d * 86400 + dat - anchor_s()) * kNsPerS + ns_of_day;
}

namespace {

// Fails the parse: what and where (0-based `at` in the text).
std::nullopt_t fail(Iso8601Error* error, std::size_t at, std::string what,
                    bool year_out_of_range = false) {
  if (error) *error = Iso8601Error{std::move(what), at + 1, year_out_of_range};
  return std::nullopt;
}

std::string two(int v) {
  char b[16];
  std::snprintf(b, sizeof b, "%02d", v);
  return b;
}

}  // namespace

std::string Iso8601Error::message(std::string_view text) const {
  std::string m = "time '";
  m.append(text).append("': ").append(what);
  if (at > 0) m.append(" at character ").append(std::to_string(at));
  return m + " (expected ISO 8601 UTC, e.g. 2026-03-01T21:30:05.25Z)";
}

std::optional<Iso8601Time> parse_iso8601(std::string_view text, Iso8601Error* error) {
  std::size_t i = 0, end = text.size();
  while (i < end && (text[i] == ' ' || text[i] == '\t')) ++i;
  while (end > i && (text[end - 1] == ' ' || text[end - 1] == '\t')) --end;
  const std::string_view s = text.substr(0, end);  // positions stay those of `text`
  if (i == end) return fail(error, i, "empty");
  Iso8601Time t;
  auto sep = [&](std::size_t at, char c) { return at < s.size() && s[at] == c; };
  if (!digits(s, i, 4, t.year) || !sep(i + 4, '-') || !digits(s, i + 5, 2, t.month) ||
      !sep(i + 7, '-') || !digits(s, i + 8, 2, t.day))
    return fail(error, i, "no date YYYY-MM-DD");
  const std::size_t date = i;
  i += 10;
  if (i >= s.size() || (s[i] != 'T' && s[i] != 't' && s[i] != ' '))
    return fail(error, i, "no time of day after the date ('T' and hh:mm)");
  ++i;
  const std::size_t time = i;
  if (!digits(s, i, 2, t.hour) || !sep(i + 2, ':') || !digits(s, i + 3, 2, t.minute))
    return fail(error, i, "no time hh:mm");
  i += 5;
  if (sep(i, ':')) {
    if (!digits(s, i + 1, 2, t.second)) return fail(error, i + 1, "seconds must be two digits");
    i += 3;
    if (i < s.size() && (s[i] == '.' || s[i] == ',')) {
      const std::size_t start = ++i;
      while (i < s.size() && s[i] >= '0' && s[i] <= '9') ++i;
      if (i == start) return fail(error, start, "no digits after the decimal mark");
      t.fraction = s.substr(start, i - start);
    }
  }
  const std::size_t zone_at = i;
  const std::string_view zone = s.substr(i);
  if (!(zone.empty() || zone == "Z" || zone == "z")) {
    const bool sign = zone[0] == '+' || zone[0] == '-';
    int hh = -1, mm = 0;
    const bool offset = sign && digits(zone, 1, 2, hh) &&
                        (zone.size() == 3 || (zone.size() == 5 && digits(zone, 3, 2, mm)) ||
                         (zone.size() == 6 && zone[3] == ':' && digits(zone, 4, 2, mm)));
    if (!offset)
      return fail(error, zone_at,
                  "unexpected '" + std::string(zone) + "' after the time (a zone is Z or +00:00)");
    if (hh != 0 || mm != 0)
      return fail(error, zone_at,
                  "offset " + std::string(zone) +
                      " is not UTC (the time columns are UTC by contract: give the time in UTC)");
  }
  if (t.month < 1 || t.month > 12) return fail(error, date + 5, "bad month " + two(t.month));
  if (t.day < 1 || t.day > days_in_month(t.year, t.month))
    return fail(error, date + 8,
                "bad day of the month (" + std::to_string(t.year) + "-" + two(t.month) + " has " +
                    std::to_string(days_in_month(t.year, t.month)) + " days)");
  if (t.hour > 23) return fail(error, time, "bad hour " + two(t.hour));
  if (t.minute > 59) return fail(error, time + 3, "bad minute " + two(t.minute));
  if (t.second > 60) return fail(error, time + 6, "bad second " + two(t.second));
  if (t.year < kMinYear || t.year > kMaxYear)
    return fail(error, date, "year " + std::to_string(t.year) + " is " + years_outside_text(),
                true);
  // Second 60 exists only at the end of a day with a leap second.
  if (t.second == 60 &&
      (t.hour != 23 || t.minute != 59 || utc_day_length_s(t.year, t.month, t.day) == 86400))
    return fail(error, time + 6, "second 60 is only valid at the end of a day with a leap second");
  return t;
}

namespace {
std::optional<std::int64_t> on_scale(const Iso8601Time& t) {
  std::int64_t frac_ns = 0, scale = kNsPerS / 10;
  const std::string_view f = t.fraction;
  for (std::size_t n = 0; n < f.size() && n < 9; ++n, scale /= 10) frac_ns += (f[n] - '0') * scale;
  if (f.size() > 9) frac_ns += f[9] >= '5';  // rounded to the nanosecond by the 10th digit
  return utc_ns_from_civil(t.year, t.month, t.day,
                           (t.hour * 3600 + t.minute * 60 + t.second) * kNsPerS + frac_ns);
}
}  // namespace

std::optional<std::int64_t> parse_iso8601_utc(std::string_view text, bool* out_of_range) {
  if (out_of_range) *out_of_range = false;
  Iso8601Error e;
  const auto t = parse_iso8601(text, out_of_range ? &e : nullptr);
  if (!t) {
    if (out_of_range) *out_of_range = e.year_out_of_range;
    return std::nullopt;
  }
  return on_scale(*t);
}

std::int64_t parse_iso8601_utc_ns(std::string_view text) {
  Iso8601Error e;
  const auto t = parse_iso8601(text, &e);
  if (!t) throw InputError(e.message(text));
  const auto ns = on_scale(*t);
  // Only a fraction that rounds up to the next second past the day's end.
  if (!ns) throw InputError(Iso8601Error{"past the end of the day", 0, false}.message(text));
  return *ns;
}

std::string format_iso8601_utc(std::int64_t unix_ns, int decimals) {
  if (decimals < 0) decimals = 0;
  if (decimals > 9) decimals = 9;
  std::int64_t unit = 1;
  for (int k = decimals; k < 9; ++k) unit *= 10;
  // Round to the unit (half up), then split; floor division for negatives.
  std::int64_t units = unix_ns / unit, rem_ns = unix_ns % unit;
  if (rem_ns < 0) {
    rem_ns += unit;
    --units;
  }
  if (2 * rem_ns >= unit) ++units;
  const std::int64_t per_s = kNsPerS / unit;
  // Whole seconds on the scale (the rounding above stays exact: days start
  // on whole seconds), then the UTC day that holds them: the scale is
  // within 27 s of POSIX time (utc_time.hpp), so it is the POSIX day or a
  // neighbour. A second past 86400 of a day is its leap second, 23:59:60.
  std::int64_t secs = units / per_s, frac = units % per_s;
  if (frac < 0) {
    frac += per_s;
    --secs;
  }
  std::int64_t days = secs / 86400;
  if (secs % 86400 < 0) --days;
  while (secs < day_start_s(days)) --days;
  while (secs >= day_start_s(days + 1)) ++days;
  const std::int64_t rem = secs - day_start_s(days);
  const bool leap = rem >= 86400;
  int y, m, d;
  civil_from_days(days, y, m, d);
  char buf[64];
  int n = std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d", y, m, d,
                        leap ? 23 : static_cast<int>(rem / 3600),
                        leap ? 59 : static_cast<int>(rem / 60 % 60),
                        leap ? static_cast<int>(rem - 86340) : static_cast<int>(rem % 60));
  if (decimals > 0)
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), ".%0*lld", decimals,
                       static_cast<long long>(frac));
  std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "Z");
  return buf;
}

int gps_minus_utc_s(std::int64_t gps_unix_ns) {
  // The step of day D takes effect at 00:00:00 UTC of D, which is GPS time
  // D × 86400 s + the new offset; before it, day D's GPS labels still have
  // the offset of the day before (leap seconds are months apart). GPS − UTC
  // was 0 at the GPS epoch and is never negative.
  std::int64_t gps_s = gps_unix_ns / kNsPerS;
  if (gps_unix_ns % kNsPerS < 0) --gps_s;
  std::int64_t day = gps_s / 86400;
  if (gps_s % 86400 < 0) --day;
  int offset = tai_utc_on_day(day) - 19;
  if (gps_s < day * 86400 + offset) offset = tai_utc_on_day(day - 1) - 19;
  return std::max(offset, 0);
}

namespace {
// GPS = TAI − 19 s and the scale is TAI − A: a constant offset; the GPS
// epoch 1980-01-06T00:00:00 (UTC = GPS then) is at this time on the scale.
std::int64_t gps_epoch_on_scale_ns() {
  return (days_from_civil(1980, 1, 6) * 86400 - (anchor_s() - 19)) * kNsPerS;
}
}  // namespace

std::int64_t gps_to_unix_utc_ns(int week, double seconds_of_week) {
  return gps_epoch_on_scale_ns() + static_cast<std::int64_t>(week) * 604800 * kNsPerS +
         std::llround(seconds_of_week * 1e9);
}

std::int64_t gps_ns_since_gps_epoch(std::int64_t t_ns) {
  return t_ns - gps_epoch_on_scale_ns();
}

TimeVerdict judge_time_stamp(const std::optional<std::int64_t>& latest, std::int64_t t,
                             const std::int64_t* next, std::size_t n_next, std::int64_t limit_ns) {
  auto near = [&](std::int64_t a, std::int64_t b) { return (a > b ? a - b : b - a) <= limit_ns; };
  if (latest && near(t, *latest)) return TimeVerdict::keep;
  if (!latest && n_next == 0) return TimeVerdict::keep;  // a log of one stamp
  std::size_t confirming = 0;
  for (std::size_t k = 0; k < n_next; ++k) confirming += near(next[k], t);
  if (2 * confirming <= n_next) return TimeVerdict::outlier;
  return !latest || t > *latest ? TimeVerdict::keep : TimeVerdict::backwards;
}

std::int64_t time_screen_limit(std::int64_t min_limit_ns, const std::int64_t* intervals,
                               std::size_t n) {
  if (n == 0) return min_limit_ns;
  std::array<std::int64_t, 15> v{};
  std::copy(intervals, intervals + n, v.begin());
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(n / 2),
                   v.begin() + static_cast<std::ptrdiff_t>(n));
  const std::int64_t m = v[n / 2];
  if (m >= std::numeric_limits<std::int64_t>::max() / 100)
    return std::numeric_limits<std::int64_t>::max();
  return std::max(min_limit_ns, 100 * m);
}

std::string utc_now_iso8601() {
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  const std::int64_t s = std::chrono::duration_cast<std::chrono::seconds>(now).count();
  return format_iso8601_utc(s * kNsPerS, 0);
}

}  // namespace tcal
