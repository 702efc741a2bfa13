#pragma once
/// @file json_file.hpp
/// Reading JSON input (calibrations, sensor profiles, campaign descriptions)
/// with errors that name the file, line and column.

#include <cstddef>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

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
nlohmann::json parse_json(const std::string& text, const std::string& source);

/// Opens a file for reading in binary mode; throws tcal::InputError "PATH:
/// is a directory" or "PATH: cannot open file: REASON".
std::ifstream open_input_file(const std::string& path);

/// Reads the whole file; throws tcal::InputError when it cannot be opened.
std::string read_text_file(const std::string& path);

/// read_text_file then parse_json.
nlohmann::json read_json_file(const std::string& path);

}  // namespace tcal
