#pragma once
/// @file number.hpp
/// The one syntax of a number in tcal's inputs (CSV fields, flags, positions
/// in flags): an optional sign, decimal digits with an optional point and an
/// optional exponent, nothing else. No surrounding blanks (callers trim),
/// no hexadecimal ("0x10", "0x1p3"), no second sign ("+-0.5"), no bare
/// exponent ("1e"), no "inf"/"nan" (refused as not finite).

#include <charconv>
#include <cmath>
#include <cstdint>
#include <optional>
#include <string_view>

namespace tcal {

enum class NumberStatus {
  ok,
  empty,
  not_a_number,  ///< not the syntax above
  out_of_range,  ///< beyond the type's range (1e999, an integer > 2^63)
  not_finite,    ///< inf, nan
};

struct ParsedNumber {
  double value = 0;
  NumberStatus status = NumberStatus::empty;
};

/// Parses the whole of `s` as a decimal number.
inline ParsedNumber parse_number(std::string_view s);

struct ParsedInteger {
  std::int64_t value = 0;
  NumberStatus status = NumberStatus::empty;
};

/// Parses the whole of `s` as a decimal integer (optional sign, digits):
/// "2.5", "1e3" and "0x10" are not integers.
inline ParsedInteger parse_integer(std::string_view s);

/// parse_number()'s value when `s` is a number, else nullopt: for readers
/// that count a bad field rather than name what is wrong with it (the NMEA
/// and NovAtel sentences).
inline std::optional<double> number_or_nullopt(std::string_view s);

/// What is wrong with a number, for messages: "is not a number", ...
const char* describe(NumberStatus status);

// Defined here, inline: the log readers parse millions of fields, and a
// call per field cost `tcal sightings` 4 % of its time.
namespace number_detail {

/// Drops an optional leading '+' (which std::from_chars refuses); false for
/// a second sign after it ("+-0.5", which from_chars would read as -0.5).
inline bool strip_plus(std::string_view& s) {
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && (s.front() == '-' || s.front() == '+')) return false;
  }
  return true;
}

inline bool starts_like_a_number(std::string_view s) {
  if (!s.empty() && s.front() == '-') s.remove_prefix(1);
  return !s.empty() && ((s.front() >= '0' && s.front() <= '9') || s.front() == '.');
}

}  // namespace number_detail

inline ParsedNumber parse_number(std::string_view s) {
  if (s.empty()) return {0, NumberStatus::empty};
  if (!number_detail::strip_plus(s)) return {0, NumberStatus::not_a_number};
  double v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec == std::errc::result_out_of_range) return {0, NumberStatus::out_of_range};
  if (ec != std::errc() || ptr != s.data() + s.size()) return {0, NumberStatus::not_a_number};
  // from_chars also reads "inf", "infinity" and "nan(...)": finite numbers
  // start with a digit or a point.
  if (!std::isfinite(v) || !number_detail::starts_like_a_number(s))
    return {0, NumberStatus::not_finite};
  return {v, NumberStatus::ok};
}

inline std::optional<double> number_or_nullopt(std::string_view s) {
  const ParsedNumber p = parse_number(s);
  if (p.status != NumberStatus::ok) return std::nullopt;
  return p.value;
}

inline ParsedInteger parse_integer(std::string_view s) {
  if (s.empty()) return {0, NumberStatus::empty};
  if (!number_detail::strip_plus(s)) return {0, NumberStatus::not_a_number};
  std::int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v, 10);
  if (ec == std::errc::result_out_of_range) return {0, NumberStatus::out_of_range};
  if (ec != std::errc() || ptr != s.data() + s.size()) return {0, NumberStatus::not_a_number};
  return {v, NumberStatus::ok};
}

}  // namespace tcal
