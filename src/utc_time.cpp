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

std::int64_t days_from_civil(int year, int month, int day) {
  const std::int64_t y = static_cast<std::int64_t>(year) - (month <= 2);
  const std::int64_t era = (y >= 0 ? y : y - 399) / 400;
  const std::int64_t yoe = y - era * 400;
  const std::int64_t mp = (month + 9) % 12;
  const std::int64_t doy = (153 * mp + 2) / 5 + day - 1;
  const std::int64_t doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
  return era * 146097 + doe - 719468;
}

void civil_from_days(std::int64_t z, int& year, int& month, int& day) {
  z += 719468;
  const std::int64_t era = (z >= 0 ? z : z - 146096) / 146097;
  const std::int64_t doe = z - era * 146097;
  const std::int64_t yoe = (doe - doe / 1460 + doe / 36524 - doe / 146096) / 365;
  const std::int64_t doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
  const std::int64_t mp = (5 * doy + 2) / 153;
  day = static_cast<int>(doy - (153 * mp + 2) / 5 + 1);
  month = static_cast<int>(mp < 10 ? mp + 3 : mp - 9);
  year = static_cast<int>(yoe + era * 400 + (month <= 2));
}

int days_in_month(int y, int m) {
  static constexpr std::array<int, 12> kDays{31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  return m == 2 && leap ? 29 : kDays[static_cast<std::size_t>(m - 1)];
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

// TAI − UTC in whole seconds from ERFA's eraDat, as steps: from the day
// `day` (days since 1970) on, TAI − UTC is `tai_utc_s`. Read once for every
// month start of 1972..kMaxYear (eraDat's table changes only at month
// starts; before 1972 UTC had no leap seconds but a drifting offset, which
// tcal does not model: 10 s, the value of 1972-01-01).
struct TaiUtcStep {
  std::int64_t day;
  int tai_utc_s;
};

const std::vector<TaiUtcStep>& tai_utc_steps() {
  static const std::vector<TaiUtcStep> steps = [] {
    std::vector<TaiUtcStep> v{{days_from_civil(1972, 1, 1), 10}};
    for (int y = 1972; y <= kMaxYear; ++y)
      for (int m = 1; m <= 12; ++m) {
        double d = 0;
        eraDat(y, m, 1, 0.0, &d);  // status 1 ("dubious year") still gives the last value
        const int s = static_cast<int>(std::lround(d));
        if (s != v.back().tai_utc_s) v.push_back({days_from_civil(y, m, 1), s});
      }
    return v;
  }();
  return steps;
}

int tai_utc_on_day(std::int64_t day) {
  const auto& v = tai_utc_steps();
  const auto it = std::upper_bound(v.begin(), v.end(), day,
                                   [](std::int64_t d, const TaiUtcStep& s) { return d < s.day; });
  return it == v.begin() ? v.front().tai_utc_s : std::prev(it)->tai_utc_s;
}

// A: TAI − UTC after the latest leap second (the scale's anchor, utc_time.hpp).
int anchor_s() {
  return tai_utc_steps().back().tai_utc_s;
}

}  // namespace

int utc_day_length_s(int year, int month, int day) {
  const std::int64_t d = days_from_civil(year, month, day);
  return 86400 + tai_utc_on_day(d + 1) - tai_utc_on_day(d);
}

std::optional<std::int64_t> utc_ns_from_civil(int year, int month, int day,
                                              std::int64_t ns_of_day) {
  if (year < kMinYear || year > kMaxYear || month < 1 || month > 12 || day < 1 ||
      day > days_in_month(year, month) || ns_of_day < 0 ||
      ns_of_day >= utc_day_length_s(year, month, day) * kNsPerS)
    return std::nullopt;
  const std::int64_t d = days_from_civil(year, month, day);
  return (d * 86400 + tai_utc_on_day(d) - anchor_s()) * kNsPerS + ns_of_day;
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
  // The continuous scale back to POSIX seconds (whole seconds apart, so the
  // rounding above stays exact), the instants of a leap second shown as
  // second 60 of the minute before the step.
  const auto& steps = tai_utc_steps();
  const std::int64_t a = anchor_s();
  std::int64_t shift_s = steps.front().tai_utc_s - a;
  bool leap = false;
  for (std::size_t k = 1; k < steps.size(); ++k) {
    const std::int64_t step_s = steps[k].day * 86400;  // POSIX second of the step
    const std::int64_t before = steps[k - 1].tai_utc_s - a, after = steps[k].tai_utc_s - a;
    if (units < (step_s + before) * per_s) break;
    leap = after > before && units < (step_s + after) * per_s;
    shift_s = leap ? before + 1 : after;  // in the leap second: shown as 23:59:60 of the day before
    if (leap) break;
  }
  units -= shift_s * per_s;
  std::int64_t secs = units / per_s, frac = units % per_s;
  if (frac < 0) {
    frac += per_s;
    --secs;
  }
  std::int64_t days = secs / 86400, rem = secs % 86400;
  if (rem < 0) {
    rem += 86400;
    --days;
  }
  int y, m, d;
  civil_from_days(days, y, m, d);
  char buf[64];
  int n = std::snprintf(buf, sizeof buf, "%04d-%02d-%02dT%02d:%02d:%02d", y, m, d,
                        static_cast<int>(rem / 3600), static_cast<int>(rem / 60 % 60),
                        static_cast<int>(rem % 60) + (leap ? 1 : 0));
  if (decimals > 0)
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), ".%0*lld", decimals,
                       static_cast<long long>(frac));
  std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "Z");
  return buf;
}

int gps_minus_utc_s(std::int64_t gps_unix_ns) {
  // The step of day D takes effect at 00:00:00 UTC of D, which is GPS time
  // that instant + the new offset.
  int offset = 0;
  for (const auto& step : tai_utc_steps()) {
    const int gps_utc = step.tai_utc_s - 19;
    if (gps_utc <= 0) continue;
    if (gps_unix_ns >= (step.day * 86400 + gps_utc) * kNsPerS) offset = gps_utc;
  }
  return offset;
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
