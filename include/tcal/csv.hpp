#pragma once
/// @file csv.hpp
/// Strict streaming CSV reader and writer (RFC 4180 quoting, UTF-8).
///
/// Conventions: one header row; a line whose first character is `#` is a
/// comment and blank lines are skipped; a UTF-8 byte-order mark and CRLF
/// line ends are accepted; a quoted field may hold commas and doubled quotes
/// but not line breaks. Every error is a tcal::InputError naming the source,
/// the 1-based line and the 1-based column (in bytes) where it was found.

#include <cstddef>
#include <cstdint>
#include <iosfwd>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace tcal {

/// One data row as read: fields unquoted, with where each began.
struct CsvRow {
  std::vector<std::string> fields;
  std::vector<std::uint32_t> columns;  ///< 1-based byte column of each field
  std::size_t line = 0;                ///< 1-based line number
  std::size_t index = 0;               ///< 1-based data-row number
};

class CsvReader {
 public:
  /// Reads up to and including the header. `source` names the input in
  /// error messages. Throws on an empty input, an empty or duplicated column
  /// name, or bytes that are not UTF-8 text.
  CsvReader(std::istream& in, std::string source);

  const std::vector<std::string>& header() const { return header_; }
  const std::string& source() const { return source_; }
  /// Data rows returned by next() so far.
  std::size_t rows_read() const { return rows_; }
  /// Index of a column by exact name.
  std::optional<std::size_t> find(std::string_view name) const;

  /// Next data row; false at the end of input. A row with more or fewer
  /// fields than the header throws.
  bool next(CsvRow& row);

  /// The field as a finite number. Leading/trailing blanks are allowed;
  /// empty, NaN, infinite or trailing-garbage fields throw.
  double number(const CsvRow& row, std::size_t col) const;
  /// As number(), but an empty field gives std::nullopt.
  std::optional<double> optional_number(const CsvRow& row, std::size_t col) const;
  /// number() within [lo, hi], else an error at the cell naming the range
  /// (a huge value written as 1e+300, not 300 digits).
  double number_in(const CsvRow& row, std::size_t col, double lo, double hi) const;

  /// Throws an InputError located at a field of a row.
  [[noreturn]] void fail(const CsvRow& row, std::size_t col, const std::string& message) const;
  /// Throws an InputError located at a header column, or at the header
  /// line alone when `col` is kNoColumn.
  [[noreturn]] void fail_header(std::size_t col, const std::string& message) const;
  static constexpr std::size_t kNoColumn = static_cast<std::size_t>(-1);

 private:
  bool read_line(std::string& line);
  void split(const std::string& line, CsvRow& row) const;

  std::istream& in_;
  std::string source_;
  std::vector<std::string> header_;
  std::vector<std::uint32_t> header_columns_;
  std::size_t header_line_ = 0;
  std::size_t line_no_ = 0;
  std::size_t rows_ = 0;
  std::string buf_;
};

/// Writes rows, quoting fields that need it.
class CsvWriter {
 public:
  explicit CsvWriter(std::ostream& out) : out_(out) {}
  void write_row(const std::vector<std::string>& fields);
  /// Writes `base` followed by `more`, without copying.
  void write_row(const std::vector<std::string>& base, const std::vector<std::string>& more);

 private:
  void write_field(std::string_view f);
  std::ostream& out_;
};

/// Formats an angle or other value with `decimals` digits after the point
/// (default 9: 1e-9° ≈ 4e-6″); never prints "-0.000…".
std::string format_fixed(double value, int decimals = 9);

}  // namespace tcal
