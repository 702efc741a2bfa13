#pragma once
/// @file number.hpp
/// The one syntax of a number in tcal's inputs (CSV fields, flags, positions
/// in flags): an optional sign, decimal digits with an optional point and an
/// optional exponent, nothing else. No surrounding blanks (callers trim),
/// no hexadecimal ("0x10", "0x1p3"), no second sign ("+-0.5"), no bare
/// exponent ("1e"), no "inf"/"nan" (refused as not finite).

#include <cstdint>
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
ParsedNumber parse_number(std::string_view s);

struct ParsedInteger {
  std::int64_t value = 0;
  NumberStatus status = NumberStatus::empty;
};

/// Parses the whole of `s` as a decimal integer (optional sign, digits):
/// "2.5", "1e3" and "0x10" are not integers.
ParsedInteger parse_integer(std::string_view s);

/// What is wrong with a number, for messages: "is not a number", ...
const char* describe(NumberStatus status);

}  // namespace tcal
