#include "tcal/csv.hpp"

#include <fmt/format.h>

#include <charconv>
#include <cmath>
#include <istream>
#include <ostream>
#include <unordered_map>

#include "tcal/error.hpp"
#include "tcal/number.hpp"

namespace tcal {
namespace {

/// Byte offset of the first invalid UTF-8 sequence or NUL, or npos.
std::size_t invalid_utf8_at(const std::string& s) {
  const auto* p = reinterpret_cast<const unsigned char*>(s.data());
  const std::size_t n = s.size();
  for (std::size_t i = 0; i < n;) {
    const unsigned char c = p[i];
    if (c == 0) return i;
    std::size_t len = 0;
    if (c < 0x80)
      len = 1;
    else if ((c & 0xE0) == 0xC0 && c >= 0xC2)
      len = 2;  // C0, C1: overlong
    else if ((c & 0xF0) == 0xE0)
      len = 3;
    else if ((c & 0xF8) == 0xF0 && c <= 0xF4)
      len = 4;  // F5..: beyond U+10FFFF
    else
      return i;
    if (i + len > n) return i;
    for (std::size_t k = 1; k < len; ++k)
      if ((p[i + k] & 0xC0) != 0x80) return i;
    // RFC 3629's table: the second byte's range after E0 (no overlong),
    // ED (no UTF-16 surrogates D800..DFFF), F0 (no overlong), F4 (nothing
    // beyond U+10FFFF).
    const unsigned char d = len > 1 ? p[i + 1] : 0;
    if ((c == 0xE0 && d < 0xA0) || (c == 0xED && d > 0x9F) || (c == 0xF0 && d < 0x90) ||
        (c == 0xF4 && d > 0x8F))
      return i;
    i += len;
  }
  return std::string::npos;
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t')) s.remove_suffix(1);
  return s;
}

std::string quoted_for_message(std::string_view s) {
  constexpr std::size_t kMax = 40;
  std::string out = "'";
  for (char c : s.substr(0, kMax)) out += (static_cast<unsigned char>(c) < 0x20) ? '?' : c;
  if (s.size() > kMax) out += "...";
  return out + "'";
}

}  // namespace

CsvReader::CsvReader(std::istream& in, std::string source) : in_(in), source_(std::move(source)) {
  std::string line;
  while (read_line(line)) {
    if (line.empty() || line[0] == '#') continue;
    CsvRow row;
    split(line, row);
    header_line_ = line_no_;
    // A hash of the names seen: a header of a million columns is checked in
    // linear time, not quadratic.
    std::unordered_map<std::string, std::size_t> seen;
    for (std::size_t i = 0; i < row.fields.size(); ++i) {
      std::string name(trim(row.fields[i]));
      if (name.empty())
        throw InputError(source_, line_no_, row.columns[i], "empty column name in header");
      if (const auto [at, fresh] = seen.emplace(name, i); !fresh)
        throw InputError(source_, line_no_, row.columns[i],
                         "duplicated column '" + name + "' (first at column " +
                             std::to_string(header_columns_[at->second]) + ")");
      header_.push_back(std::move(name));
      header_columns_.push_back(row.columns[i]);
    }
    return;
  }
  throw InputError(source_, 0, 0, "no header row (the file is empty or holds only comments)");
}

bool CsvReader::read_line(std::string& line) {
  if (!std::getline(in_, line)) return false;
  ++line_no_;
  if (!line.empty() && line.back() == '\r') line.pop_back();
  if (line_no_ == 1 && line.rfind("\xEF\xBB\xBF", 0) == 0) line.erase(0, 3);
  if (const std::size_t bad = invalid_utf8_at(line); bad != std::string::npos)
    throw InputError(source_, line_no_, bad + 1, "not UTF-8 text (binary data?)");
  return true;
}

void CsvReader::split(const std::string& line, CsvRow& row) const {
  row.fields.clear();
  row.columns.clear();
  row.line = line_no_;
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (true) {
    row.columns.push_back(static_cast<std::uint32_t>(i + 1));
    std::string field;
    std::size_t j = i;
    while (j < n && (line[j] == ' ' || line[j] == '\t')) ++j;
    if (j < n && line[j] == '"') {
      const std::size_t open = j;
      ++j;
      while (true) {
        if (j >= n) throw InputError(source_, line_no_, open + 1, "unterminated quoted field");
        if (line[j] == '"') {
          if (j + 1 < n && line[j + 1] == '"') {
            field += '"';
            j += 2;
            continue;
          }
          ++j;
          break;
        }
        field += line[j++];
      }
      while (j < n && (line[j] == ' ' || line[j] == '\t')) ++j;
      if (j < n && line[j] != ',')
        throw InputError(source_, line_no_, j + 1, "text after a closing quote");
    } else {
      const std::size_t end = line.find(',', i);
      j = end == std::string::npos ? n : end;
      field.assign(line, i, j - i);
      if (field.find('"') != std::string::npos)
        throw InputError(source_, line_no_, i + field.find('"') + 1,
                         "quote inside an unquoted field");
    }
    row.fields.push_back(std::move(field));
    if (j >= n) break;
    i = j + 1;  // past the comma
  }
}

bool CsvReader::next(CsvRow& row) {
  while (read_line(buf_)) {
    if (buf_.empty() || buf_[0] == '#') continue;
    if (trim(buf_).empty()) continue;
    split(buf_, row);
    row.index = ++rows_;
    if (row.fields.size() < header_.size())
      throw InputError(source_, line_no_, buf_.size() + 1,
                       fmt::format("row has {} fields, the header has {} (missing '{}')",
                                   row.fields.size(), header_.size(), header_[row.fields.size()]));
    if (row.fields.size() > header_.size())
      throw InputError(
          source_, line_no_, row.columns[header_.size()],
          fmt::format("row has {} fields, the header has {}", row.fields.size(), header_.size()));
    return true;
  }
  return false;
}

std::optional<std::size_t> CsvReader::find(std::string_view name) const {
  for (std::size_t i = 0; i < header_.size(); ++i)
    if (header_[i] == name) return i;
  return std::nullopt;
}

std::optional<double> CsvReader::optional_number(const CsvRow& row, std::size_t col) const {
  const std::string_view s = trim(row.fields[col]);
  if (s.empty()) return std::nullopt;
  const ParsedNumber p = parse_number(s);
  if (p.status != NumberStatus::ok)
    fail(row, col,
         "column '" + header_[col] + "': " + quoted_for_message(s) + " " + describe(p.status));
  return p.value;
}

double CsvReader::number(const CsvRow& row, std::size_t col) const {
  const auto v = optional_number(row, col);
  if (!v) fail(row, col, "column '" + header_[col] + "' is empty");
  return *v;
}

double CsvReader::number_in(const CsvRow& row, std::size_t col, double lo, double hi) const {
  const double v = number(row, col);
  if (v < lo || v > hi)
    fail(row, col,
         "column '" + header_[col] +
             "': " + (std::abs(v) < 1e9 ? format_fixed(v, 6) : fmt::format("{:g}", v)) +
             " is outside [" + fmt::format("{:g}", lo) + ", " + fmt::format("{:g}", hi) + "]");
  return v;
}

void CsvReader::fail(const CsvRow& row, std::size_t col, const std::string& message) const {
  throw InputError(source_, row.line, col < row.columns.size() ? row.columns[col] : 0, message);
}

void CsvReader::fail_header(std::size_t col, const std::string& message) const {
  throw InputError(source_, header_line_, col < header_columns_.size() ? header_columns_[col] : 0,
                   message);
}

void CsvWriter::write_field(std::string_view f) {
  if (f.find_first_of(",\"\r\n") == std::string_view::npos) {
    out_ << f;
    return;
  }
  out_ << '"';
  for (char c : f) {
    if (c == '"') out_ << '"';
    out_ << c;
  }
  out_ << '"';
}

void CsvWriter::write_row(const std::vector<std::string>& fields) {
  write_row(fields, {});
}

void CsvWriter::write_row(const std::vector<std::string>& base,
                          const std::vector<std::string>& more) {
  bool first = true;
  for (const auto* part : {&base, &more})
    for (const auto& f : *part) {
      if (!first) out_ << ',';
      first = false;
      write_field(f);
    }
  out_ << '\n';
}

std::string format_fixed(double value, int decimals) {
  std::string s = fmt::format("{:.{}f}", value, decimals);
  if (s[0] == '-' && s.find_first_not_of("-0.") == std::string::npos) s.erase(0, 1);
  return s;
}

}  // namespace tcal
