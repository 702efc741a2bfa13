#include "tcal/tpoint.hpp"

#include <fmt/format.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <istream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/number.hpp"

namespace tcal {
namespace {

struct Field {
  std::string_view text;
  std::size_t column = 0;  // 1-based
};

bool is_blank(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\v' || c == '\f';
}

/// The blank-separated fields of `line` into `out` (reused: one allocation
/// for the whole file). With `comments`, a field starting with '!' ends the
/// line: the run parameters and sightings may carry a trailing comment.
void split_fields(std::string_view line, bool comments, std::vector<Field>& out) {
  out.clear();
  std::size_t k = 0;
  while (k < line.size()) {
    while (k < line.size() && is_blank(line[k])) ++k;
    const std::size_t start = k;
    while (k < line.size() && !is_blank(line[k])) ++k;
    if (k == start) break;
    if (comments && line[start] == '!') break;
    out.push_back({line.substr(start, k - start), start + 1});
  }
}

/// Where a missing field would go: just after the last one.
std::size_t end_column(const std::vector<Field>& f) {
  return f.empty() ? 1 : f.back().column + f.back().text.size();
}

/// A field as the messages show it: quoted, control bytes as '?', long
/// fields cut (a binary file's "field" can be kilobytes).
std::string quoted(std::string_view s) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  for (char c : s.substr(0, kMax)) out += static_cast<unsigned char>(c) < 0x20 ? '?' : c;
  if (s.size() > kMax) out += "...";
  return out + "'";
}

struct Problem {
  std::size_t column = 0;
  std::string message;
};

constexpr const char* kRunParameters =
    "expected TPOINT's run parameters 'latitude_deg latitude_arcmin latitude_arcsec "
    "[year month day [temperature pressure height humidity ...]]'";

/// What makes `f` not a run-parameter line (header comment, item 3), if
/// anything.
std::optional<Problem> run_parameters_problem(const std::vector<Field>& f) {
  static constexpr const char* kName[] = {"latitude degrees",
                                          "latitude arcminutes",
                                          "latitude arcseconds",
                                          "year",
                                          "month",
                                          "day",
                                          "temperature",
                                          "pressure",
                                          "height",
                                          "relative humidity",
                                          "wavelength",
                                          "lapse rate"};
  // Whole numbers in [lo, hi] for the degrees, arcminutes and the date.
  struct Whole {
    std::size_t index;
    std::int64_t lo, hi;
  };
  static constexpr Whole kWhole[] = {
      {0, -90, 90}, {1, 0, 59}, {3, 1000, 9999}, {4, 1, 12}, {5, 1, 31}};
  for (std::size_t k = 0; k < f.size(); ++k) {
    const std::string name =
        k < std::size(kName) ? std::string(kName[k]) : fmt::format("field {}", k + 1);
    const ParsedNumber p = parse_number(f[k].text);
    if (p.status != NumberStatus::ok)
      return Problem{f[k].column, fmt::format("{}: {} {} {}", kRunParameters, name,
                                              quoted(f[k].text), describe(p.status))};
    for (const Whole& w : kWhole) {
      if (w.index != k) continue;
      const ParsedInteger i = parse_integer(f[k].text);
      if (i.status != NumberStatus::ok)
        return Problem{f[k].column, fmt::format("{}: {} {} is not a whole number", kRunParameters,
                                                name, quoted(f[k].text))};
      if (i.value < w.lo || i.value > w.hi)
        return Problem{f[k].column, fmt::format("{}: {} {} is outside [{}, {}]", kRunParameters,
                                                name, i.value, w.lo, w.hi)};
    }
    if (k == 2 && !(p.value >= 0 && p.value < 60))
      return Problem{f[k].column, fmt::format("{}: {} {} is outside [0, 60)", kRunParameters, name,
                                              quoted(f[k].text))};
  }
  if (f.size() < 3)
    return Problem{end_column(f), fmt::format("{}: the latitude needs degrees, arcminutes and "
                                              "arcseconds, the line has {} field{}",
                                              kRunParameters, f.size(), f.size() == 1 ? "" : "s")};
  if (f.size() == 4 || f.size() == 5)
    return Problem{end_column(f),
                   fmt::format("{}: the date needs year, month and day", kRunParameters)};
  return std::nullopt;
}

/// A line of numbers only that could be the run parameters or a sighting:
/// where the caption should be, it means the caption is missing.
bool looks_like_numbers(const std::vector<Field>& f) {
  if (f.size() < 3) return false;
  for (const Field& x : f)
    if (parse_number(x.text).status != NumberStatus::ok) return false;
  return f.size() >= 4 || !run_parameters_problem(f);
}

bool is_end(const std::vector<Field>& f) {
  return f.size() == 1 && f[0].text == "END";
}

/// The keyword of an option record (`: ALTAZ` or `:ALTAZ`) and its column.
Field option_keyword(const std::vector<Field>& f) {
  if (f[0].text.size() > 1) return {f[0].text.substr(1), f[0].column + 1};
  if (f.size() > 1) return f[1];
  return {std::string_view(), f[0].column};
}

bool equals_ignoring_case(std::string_view a, std::string_view b) {
  if (a.size() != b.size()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const auto up = [](char c) { return c >= 'a' && c <= 'z' ? static_cast<char>(c - 32) : c; };
    if (up(a[k]) != up(b[k])) return false;
  }
  return true;
}

}  // namespace

std::size_t for_each_tpoint_sighting(std::istream& in, const std::string& source,
                                     const std::function<void(const Sighting&)>& each) {
  static constexpr const char* kAngle[4] = {"A_obs", "E_obs", "A_raw", "E_raw"};
  enum class Expect { caption, run_parameters, sightings };
  Expect expect = Expect::caption;
  std::size_t count = 0;
  std::size_t lineno = 0;
  std::string line;
  std::vector<Field> f;
  while (std::getline(in, line)) {
    ++lineno;
    // The caption is text: a '!' inside it is not a comment.
    split_fields(line, expect != Expect::caption, f);
    if (f.empty() || f[0].text[0] == '!') continue;
    if (is_end(f)) break;
    if (f[0].text[0] == ':') {
      if (expect == Expect::sightings)
        throw InputError(source, lineno, f[0].column,
                         "option record after the run parameters (TPOINT's option records come "
                         "before the run-parameter line)");
      const Field key = option_keyword(f);
      if (equals_ignoring_case(key.text, "EQUAT"))
        throw InputError(source, lineno, key.column,
                         "option EQUAT: equatorial (RA/Dec) data; tcal reads TPOINT alt-az data "
                         "files only");
      continue;
    }
    if (expect == Expect::caption) {
      if (looks_like_numbers(f))
        throw InputError(source, lineno, f[0].column,
                         "expected the caption (TPOINT's first record, a line of text) before the "
                         "run parameters, found a line of numbers");
      expect = Expect::run_parameters;
      continue;
    }
    if (expect == Expect::run_parameters) {
      if (const auto p = run_parameters_problem(f))
        throw InputError(source, lineno, p->column, p->message);
      expect = Expect::sightings;
      continue;
    }
    double v[4];
    for (std::size_t k = 0; k < 4 && k < f.size(); ++k) {
      const ParsedNumber p = parse_number(f[k].text);
      if (p.status != NumberStatus::ok)
        throw InputError(source, lineno, f[k].column,
                         fmt::format("{} {} {}", kAngle[k], quoted(f[k].text), describe(p.status)));
      v[k] = p.value;
      if ((k == 1 || k == 3) && std::abs(v[k]) > 90.0)
        throw InputError(source, lineno, f[k].column,
                         fmt::format("{} {} is outside [-90, 90]", kAngle[k], v[k]));
      if ((k == 0 || k == 2) && std::abs(v[k]) > 720.0)
        throw InputError(source, lineno, f[k].column,
                         fmt::format("{} {} is outside [-720, 720]", kAngle[k], v[k]));
    }
    if (f.size() < 4)
      throw InputError(source, lineno, end_column(f),
                       fmt::format("expected a sighting 'A_obs E_obs A_raw E_raw' (degrees), "
                                   "found {} field{}",
                                   f.size(), f.size() == 1 ? "" : "s"));
    Sighting s;
    s.line = lineno;
    s.id = std::to_string(++count);
    s.target_n = AzElDeg{wrap_0_360_deg(180.0 - v[0]), v[1]};
    s.encoder = AzElDeg{wrap_0_360_deg(180.0 - v[2]), v[3]};
    each(s);
  }
  if (expect == Expect::caption)
    throw InputError(source, lineno, 0,
                     "no caption, run parameters or sightings in the TPOINT file");
  if (expect == Expect::run_parameters)
    throw InputError(source, lineno, 0,
                     std::string(kRunParameters) + " after the caption, found none");
  if (count == 0) throw InputError(source, lineno, 0, "no sightings in the TPOINT file");
  return count;
}

std::vector<Sighting> read_tpoint(std::istream& in, const std::string& source) {
  std::vector<Sighting> out;
  for_each_tpoint_sighting(in, source, [&](const Sighting& s) { out.push_back(s); });
  return out;
}

std::vector<Sighting> read_tpoint(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path, 0, 0, "cannot open file");
  return read_tpoint(f, path);
}

}  // namespace tcal
