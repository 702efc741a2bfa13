#pragma once
/// @file text_fields.hpp
/// The comma-separated fields of an NMEA sentence or a NovAtel ASCII log
/// (internal to the readers). The CSV reader has its own (quotes) and the
/// TPOINT reader its own (runs of blanks, columns, '!' comments): different
/// grammars, not copies of this one.

#include <string_view>
#include <vector>

namespace tcal {

/// The fields of `s` between separators `sep`: n separators give n + 1
/// fields, empty ones included ("a,,b" is "a", "", "b"; "" is one empty field).
inline std::vector<std::string_view> split_fields(std::string_view s, char sep) {
  std::vector<std::string_view> f;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= s.size(); ++i)
    if (i == s.size() || s[i] == sep) {
      f.push_back(s.substr(start, i - start));
      start = i + 1;
    }
  return f;
}

}  // namespace tcal
