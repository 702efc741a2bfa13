#pragma once
/// @file json_file.hpp
/// Reading JSON input (calibrations, sensor profiles, campaign descriptions)
/// with errors that name the file, line and column.

#include <cstddef>
#include <cstdint>
#include <initializer_list>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "tcal/closest_name.hpp"

namespace tcal {

/// 1-based line and column (in bytes) of a byte offset in a text.
struct TextPosition {
  std::size_t line = 0, column = 0;
};
TextPosition text_position(const std::string& text, std::size_t offset);

/// Where `"key"` first appears in the text (0, 0 when absent): nlohmann keeps
/// no positions, and the keys checked by tcal occur once in a good file.
TextPosition key_position(const std::string& text, const std::string& key);

/// Limits of every JSON input tcal reads (calibrations, profiles, campaign
/// descriptions are a few kB).
inline constexpr std::size_t kMaxJsonDepth = 64;
inline constexpr std::size_t kMaxJsonBytes = std::size_t(64) << 20;

/// Parses JSON text. Throws tcal::InputError "SOURCE:LINE:COL: ..." for a
/// syntax error ("malformed JSON: ..."), nesting deeper than kMaxJsonDepth,
/// a key given twice in one object ("duplicate key 'K'", at the second one),
/// and text longer than kMaxJsonBytes.
/// Where each key of a JSON text is: the JSON pointer (RFC 6901) of the
/// member, e.g. "/targets/1/az_deg", to the position of its key.
using JsonKeyPositions = std::unordered_map<std::string, TextPosition>;

nlohmann::json parse_json(const std::string& text, const std::string& source,
                          JsonKeyPositions* positions = nullptr);

/// read_text_file() (input_file.hpp) then parse_json.
nlohmann::json read_json_file(const std::string& path, JsonKeyPositions* positions = nullptr);

/// Reads the members of a configuration object (campaign descriptions,
/// sensor profiles) with errors at the key's file:line:col: unknown keys
/// refused with the closest known key as a suggestion, numbers checked for
/// type (integers where integers are meant) and range. `pointer` is the
/// JSON pointer of the object read ("" for the top level).
class JsonChecker {
 public:
  JsonChecker(std::string source, JsonKeyPositions positions)
      : source_(std::move(source)), positions_(std::move(positions)) {}

  /// Throws tcal::InputError at the key `pointer` ("/level/tilt_deg"), or at
  /// its parent's key when it has no key of its own.
  [[noreturn]] void fail(const std::string& pointer, const std::string& message) const;

  /// `j` must be an object whose keys are all in `known`.
  void expect_keys(const nlohmann::json& j, const std::string& pointer,
                   std::initializer_list<std::string_view> known) const;
  /// The member `key` of object `j` as a number in [lo, hi], or `def`.
  double number(const nlohmann::json& j, const std::string& pointer, const std::string& key,
                double def, double lo, double hi) const;
  /// As number(), but a whole number (2.5 is refused; 1e3 is 1000).
  std::int64_t integer(const nlohmann::json& j, const std::string& pointer, const std::string& key,
                       std::int64_t def, std::int64_t lo, std::int64_t hi) const;
  /// The member `key` of `j` as an object (empty when absent).
  nlohmann::json object(const nlohmann::json& j, const std::string& pointer,
                        const std::string& key) const;

  const std::string& source() const { return source_; }

 private:
  std::string source_;
  JsonKeyPositions positions_;
};


}  // namespace tcal
