#pragma once
/// @file utc_time.hpp
/// UTC time stamps of the logs (SPEC 5.1): ISO 8601 text, civil dates, and
/// GPS week/seconds → UTC with the leap-second table.
///
/// Conventions: a time is an integer count (`std::int64_t`, suffix `_ns`)
/// of nanoseconds since 1970-01-01T00:00:00 UTC, leap seconds not counted
/// (POSIX time), so one UTC day is always 86400 s. Integers, because a
/// double of seconds since 1970 resolves only 2.4e-7 s today, which would
/// show as 2e-6° in an attitude interpolated at 10°/s; int64 ns reach the
/// year 2262.
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

namespace tcal {

/// Days from 1970-01-01 to the civil (proleptic Gregorian) date y-m-d
/// (H. Hinnant's days_from_civil algorithm; exact for all int dates).
std::int64_t days_from_civil(int year, int month, int day);

/// Parses ISO 8601 date-time `YYYY-MM-DDThh:mm:ss[.fff…][Z|+00:00]` (a space
/// may replace `T`; no suffix means UTC). Only UTC offsets of zero are
/// accepted: the logs are UTC by contract. Seconds up to 60.999… (a leap
/// second is folded onto the next second's start). Returns nullopt when the
/// text is not such a time.
/// Fractions beyond 9 digits are rounded to the nanosecond.
std::optional<std::int64_t> parse_iso8601_utc(std::string_view text);

/// Formats as `YYYY-MM-DDThh:mm:ss.ffffffZ` with `decimals` digits (0..9)
/// after the point, rounded to that digit.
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
/// on the GPS scale, i.e. UTC + offset): 0 at the GPS epoch 1980-01-06, +1 per leap
/// second of the IERS table, 18 s since 2017-01-01 (the last leap second up
/// to the time of writing; IERS Bulletin C 70, July 2025, announced none).
int gps_minus_utc_s(std::int64_t gps_unix_ns);

/// GPS week (full, not modulo 1024) and seconds of the week → UTC
/// nanoseconds since 1970 (seconds of week rounded to the nanosecond) (IS-GPS-200 §20.3.3.5.2.4:
/// UTC = GPS time − ΔtLS). GPS time 0 is 1980-01-06T00:00:00 UTC.
std::int64_t gps_to_unix_utc_ns(int week, double seconds_of_week);

}  // namespace tcal
