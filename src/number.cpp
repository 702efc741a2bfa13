#include "tcal/number.hpp"

#include <charconv>
#include <cmath>

namespace tcal {
namespace {

/// Drops an optional leading '+' (which std::from_chars refuses); false for
/// a second sign after it ("+-0.5", which from_chars would read as -0.5).
bool strip_plus(std::string_view& s) {
  if (!s.empty() && s.front() == '+') {
    s.remove_prefix(1);
    if (!s.empty() && (s.front() == '-' || s.front() == '+')) return false;
  }
  return true;
}

bool starts_like_a_number(std::string_view s) {
  if (!s.empty() && s.front() == '-') s.remove_prefix(1);
  return !s.empty() && ((s.front() >= '0' && s.front() <= '9') || s.front() == '.');
}

}  // namespace

ParsedNumber parse_number(std::string_view s) {
  if (s.empty()) return {0, NumberStatus::empty};
  if (!strip_plus(s)) return {0, NumberStatus::not_a_number};
  double v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec == std::errc::result_out_of_range) return {0, NumberStatus::out_of_range};
  if (ec != std::errc() || ptr != s.data() + s.size()) return {0, NumberStatus::not_a_number};
  // from_chars also reads "inf", "infinity" and "nan(...)": finite numbers
  // start with a digit or a point.
  if (!std::isfinite(v) || !starts_like_a_number(s)) return {0, NumberStatus::not_finite};
  return {v, NumberStatus::ok};
}

ParsedInteger parse_integer(std::string_view s) {
  if (s.empty()) return {0, NumberStatus::empty};
  if (!strip_plus(s)) return {0, NumberStatus::not_a_number};
  std::int64_t v = 0;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), v, 10);
  if (ec == std::errc::result_out_of_range) return {0, NumberStatus::out_of_range};
  if (ec != std::errc() || ptr != s.data() + s.size()) return {0, NumberStatus::not_a_number};
  return {v, NumberStatus::ok};
}

const char* describe(NumberStatus status) {
  switch (status) {
    case NumberStatus::ok:
      return "is a number";
    case NumberStatus::empty:
      return "is empty";
    case NumberStatus::not_a_number:
      return "is not a number";
    case NumberStatus::out_of_range:
      return "is out of range";
    case NumberStatus::not_finite:
      return "is not finite";
  }
  return "is not a number";
}

}  // namespace tcal
