#include "tcal/options.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdlib>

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

namespace {
/// `x` as %g writes it, unless that would hide what is wrong with it
/// (10.0000001 outside [-10, 10] is not "10"): then every digit it needs.
std::string number_text(double x) {
  const std::string g = fmt::format("{:g}", x);
  return std::strtod(g.c_str(), nullptr) == x ? g : fmt::format("{}", x);
}
}  // namespace

std::string range_problem(double x, const NumberRange& range) {
  if (!std::isfinite(x)) return fmt::format("{:g} {}", x, describe(NumberStatus::not_finite));
  if (range.contains(x)) return {};
  return number_text(x) + " is outside " + range.text();
}

double checked_in(double x, const NumberRange& range, const std::string& name) {
  const std::string why = range_problem(x, range);
  if (!why.empty()) throw InputError(name + ": " + why);
  return x;
}

}  // namespace tcal
