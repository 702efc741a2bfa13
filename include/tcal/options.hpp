#pragma once
/// @file options.hpp
/// What the faces of tcal (command-line flags, Python keywords, JSON
/// configuration keys) share about an option: how each names it and the
/// one way a number outside its interval is told. Each verb's options are
/// a request struct checked by one library function (fine_request.hpp for
/// `tcal fine`), so a bad value gets the same message through every face,
/// only the option's name spelt as that face spells it.
///
/// Conventions: values in the units of the interface (degrees, seconds,
/// metres), as the user gives them.

#include <string>
#include <string_view>

namespace tcal {

/// How a face spells an option whose key is `snake_case`.
enum class OptionFace {
  flag,     ///< "--sigma-heading": the command line
  keyword,  ///< "sigma_heading": Python keywords and configuration keys
};

/// The option `key` ("sigma_heading") as `face` spells it.
std::string option_name(std::string_view key, OptionFace face);

/// An interval of allowed values: [lo, hi], or (lo, hi] when `open_low`.
struct NumberRange {
  double lo = 0, hi = 0;
  bool open_low = false;
  bool contains(double x) const { return x <= hi && (open_low ? x > lo : x >= lo); }
  /// "[0, 90]", "(0, 1e+06]".
  std::string text() const;
};

/// Why `x` is not in `range`, or empty when it is: "-1 is outside [0, 90]",
/// "nan is not finite" (the words every face uses).
std::string range_problem(double x, const NumberRange& range);

/// `x`, or tcal::InputError "NAME: <range_problem>" when it is not in `range`.
double checked_in(double x, const NumberRange& range, const std::string& name);

}  // namespace tcal
