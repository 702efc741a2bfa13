#include "tcal/utc_time.hpp"

#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>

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

namespace {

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

bool digits(std::string_view s, std::size_t at, std::size_t n, int& out) {
  if (at + n > s.size()) return false;
  out = 0;
  for (std::size_t k = at; k < at + n; ++k) {
    if (s[k] < '0' || s[k] > '9') return false;
    out = out * 10 + (s[k] - '0');
  }
  return true;
}

int days_in_month(int y, int m) {
  static constexpr std::array<int, 12> kDays{31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  const bool leap = (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
  return m == 2 && leap ? 29 : kDays[static_cast<std::size_t>(m - 1)];
}

// Leap seconds: the UTC date from which GPS − UTC takes the value (IERS
// Bulletin C; USNO list of leap seconds).
struct LeapStep {
  int year, month, offset_s;
};
constexpr std::array<LeapStep, 18> kLeapSteps{{{1981, 7, 1},
                                               {1982, 7, 2},
                                               {1983, 7, 3},
                                               {1985, 7, 4},
                                               {1988, 1, 5},
                                               {1990, 1, 6},
                                               {1991, 1, 7},
                                               {1992, 7, 8},
                                               {1993, 7, 9},
                                               {1994, 7, 10},
                                               {1996, 1, 11},
                                               {1997, 7, 12},
                                               {1999, 1, 13},
                                               {2006, 1, 14},
                                               {2009, 1, 15},
                                               {2012, 7, 16},
                                               {2015, 7, 17},
                                               {2017, 1, 18}}};

}  // namespace

std::optional<std::int64_t> parse_iso8601_utc(std::string_view s) {
  int y, mo, d, h, mi, sec;
  if (!digits(s, 0, 4, y) || s.size() < 19 || s[4] != '-' || !digits(s, 5, 2, mo) || s[7] != '-' ||
      !digits(s, 8, 2, d) || (s[10] != 'T' && s[10] != ' ') || !digits(s, 11, 2, h) ||
      s[13] != ':' || !digits(s, 14, 2, mi) || s[16] != ':' || !digits(s, 17, 2, sec))
    return std::nullopt;
  if (mo < 1 || mo > 12 || d < 1 || d > days_in_month(y, mo) || h > 23 || mi > 59 || sec > 60)
    return std::nullopt;
  std::size_t i = 19;
  std::int64_t frac_ns = 0;
  if (i < s.size() && (s[i] == '.' || s[i] == ',')) {
    std::int64_t scale = kNsPerS / 10;
    std::size_t n = 0;
    bool round_up = false;
    for (++i; i < s.size() && s[i] >= '0' && s[i] <= '9'; ++i, ++n) {
      if (n < 9)
        frac_ns += (s[i] - '0') * scale;
      else if (n == 9)
        round_up = s[i] >= '5';
      scale /= 10;
    }
    if (n == 0 || n > 30) return std::nullopt;
    frac_ns += round_up;
  }
  const std::string_view rest = s.substr(i);
  if (!(rest.empty() || rest == "Z" || rest == "z" || rest == "+00:00" || rest == "+0000" ||
        rest == "-00:00"))
    return std::nullopt;
  return (days_from_civil(y, mo, d) * 86400 + h * 3600 + mi * 60 + sec) * kNsPerS + frac_ns;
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
                        static_cast<int>(rem % 60));
  if (decimals > 0)
    n += std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), ".%0*lld", decimals,
                       static_cast<long long>(frac));
  std::snprintf(buf + n, sizeof buf - static_cast<std::size_t>(n), "Z");
  return buf;
}

int gps_minus_utc_s(std::int64_t gps_unix_ns) {
  int offset = 0;
  for (const auto& step : kLeapSteps) {
    // The step takes effect at 00:00:00 UTC of its date, which is GPS time
    // that instant + the new offset.
    const std::int64_t at_gps_ns =
        (days_from_civil(step.year, step.month, 1) * 86400 + step.offset_s) * kNsPerS;
    if (gps_unix_ns >= at_gps_ns) offset = step.offset_s;
  }
  return offset;
}

std::int64_t gps_to_unix_utc_ns(int week, double seconds_of_week) {
  const std::int64_t gps_epoch_ns = days_from_civil(1980, 1, 6) * 86400 * kNsPerS;
  const std::int64_t gps_ns = gps_epoch_ns + static_cast<std::int64_t>(week) * 604800 * kNsPerS +
                              std::llround(seconds_of_week * 1e9);
  return gps_ns - static_cast<std::int64_t>(gps_minus_utc_s(gps_ns)) * kNsPerS;
}

std::string utc_now_iso8601() {
  const auto now = std::chrono::system_clock::now().time_since_epoch();
  const std::int64_t s = std::chrono::duration_cast<std::chrono::seconds>(now).count();
  return format_iso8601_utc(s * kNsPerS, 0);
}

}  // namespace tcal
