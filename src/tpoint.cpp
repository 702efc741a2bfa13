#include "tcal/tpoint.hpp"

#include <cctype>
#include <charconv>
#include <fstream>
#include <istream>
#include <sstream>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"

namespace tcal {
namespace {

struct Field {
  std::string text;
  std::size_t column = 0;  // 1-based
};

std::vector<Field> split_fields(const std::string& line) {
  std::vector<Field> f;
  std::size_t k = 0;
  while (k < line.size()) {
    while (k < line.size() && std::isspace(static_cast<unsigned char>(line[k]))) ++k;
    const std::size_t start = k;
    while (k < line.size() && !std::isspace(static_cast<unsigned char>(line[k]))) ++k;
    if (k > start) f.push_back({line.substr(start, k - start), start + 1});
  }
  return f;
}

/// A number, or nothing when the field is not entirely one.
std::optional<double> number_of(const std::string& s) {
  double v = 0;
  const char* b = s.data() + (s.size() > 1 && s[0] == '+' ? 1 : 0);
  const auto [end, ec] = std::from_chars(b, s.data() + s.size(), v);
  if (ec != std::errc() || end != s.data() + s.size()) return std::nullopt;
  return v;
}

bool is_data_line(const std::vector<Field>& f) {
  if (f.size() < 4) return false;
  for (int k = 0; k < 4; ++k)
    if (!number_of(f[k].text)) return false;
  return true;
}

}  // namespace

std::vector<Sighting> read_tpoint(std::istream& in, const std::string& source) {
  std::vector<Sighting> out;
  std::string line;
  std::size_t lineno = 0;
  int header_lines = 0;  // the caption and the run parameters precede the data
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    const std::vector<Field> f = split_fields(line);
    if (f.empty() || f[0].text[0] == '!') continue;
    if (f[0].text == "END") break;
    if (header_lines < 2) {
      ++header_lines;
      continue;
    }
    if (!is_data_line(f))
      throw InputError(source, lineno, f[0].column,
                       "expected a sighting 'A_obs E_obs A_raw E_raw' (degrees)");
    double v[4];
    for (int k = 0; k < 4; ++k) {
      v[k] = *number_of(f[k].text);
      if (!std::isfinite(v[k])) throw InputError(source, lineno, f[k].column, "not a finite number");
      if ((k == 1 || k == 3) && std::abs(v[k]) > 90.0)
        throw InputError(source, lineno, f[k].column, "elevation outside [-90, 90]");
      if ((k == 0 || k == 2) && std::abs(v[k]) > 720.0)
        throw InputError(source, lineno, f[k].column, "azimuth outside [-720, 720]");
    }
    Sighting s;
    s.line = lineno;
    s.id = std::to_string(out.size() + 1);
    s.target_n = AzElDeg{wrap_0_360_deg(180.0 - v[0]), v[1]};
    s.encoder = AzElDeg{wrap_0_360_deg(180.0 - v[2]), v[3]};
    out.push_back(s);
  }
  if (out.empty()) throw InputError(source, lineno, 0, "no sightings in the TPOINT file");
  return out;
}

std::vector<Sighting> read_tpoint(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(path, 0, 0, "cannot open file");
  return read_tpoint(f, path);
}

}  // namespace tcal
