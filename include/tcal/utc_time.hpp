#pragma once
/// @file utc_time.hpp
/// UTC time stamps of the logs (SPEC 5.1): ISO 8601 text, civil dates, and
/// GPS week/seconds → UTC with the leap-second table.
///
/// Conventions: a time is a `double` count of SI seconds since
/// 1970-01-01T00:00:00 UTC, leap seconds not counted (POSIX time), so one
/// UTC day is always 86400 s. A double resolves 2.4e-7 s at the dates of
/// interest (2^-22 s near 1.8e9 s), far below the 1e-3..1e-2 s of the logs;
/// differences of nearby times are exact to that resolution.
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
std::optional<double> parse_iso8601_utc(std::string_view text);

/// Formats as `YYYY-MM-DDThh:mm:ss.ffffffZ` with `decimals` digits (0..9)
/// after the point, rounded to that digit.
std::string format_iso8601_utc(double unix_s, int decimals = 6);

/// GPS − UTC in whole seconds at a GPS time (seconds since 1970-01-01 on the
/// GPS scale, i.e. UTC + offset): 0 at the GPS epoch 1980-01-06, +1 per leap
/// second of the IERS table, 18 s since 2017-01-01 (the last leap second up
/// to the time of writing; IERS Bulletin C 70, July 2025, announced none).
int gps_minus_utc_s(double gps_unix_s);

/// GPS week (full, not modulo 1024) and seconds of the week → UTC seconds
/// since 1970 (IS-GPS-200 §20.3.3.5.2.4: UTC = GPS time − ΔtLS). GPS
/// time 0 is 1980-01-06T00:00:00 UTC.
double gps_to_unix_utc(int week, double seconds_of_week);

}  // namespace tcal
