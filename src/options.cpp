#include "tcal/options.hpp"

#include <fmt/format.h>

#include <cmath>

#include "tcal/error.hpp"
#include "tcal/number.hpp"

namespace tcal {

std::string option_name(std::string_view key, OptionFace face) {
  if (face == OptionFace::keyword) return std::string(key);
  std::string s = "--";
  for (char c : key) s += c == '_' ? '-' : c;
  return s;
}

std::string NumberRange::text() const {
  return fmt::format("{}{:g}, {:g}]", open_low ? "(" : "[", lo, hi);
}

std::string range_problem(double x, const NumberRange& range) {
  if (!std::isfinite(x)) return fmt::format("{:g} {}", x, describe(NumberStatus::not_finite));
  if (range.contains(x)) return {};
  return fmt::format("{:g} is outside {}", x, range.text());
}

double checked_in(double x, const NumberRange& range, const std::string& name) {
  const std::string why = range_problem(x, range);
  if (!why.empty()) throw InputError(name + ": " + why);
  return x;
}

}  // namespace tcal
