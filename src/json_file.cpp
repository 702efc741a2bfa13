#include "tcal/json_file.hpp"

#include <fstream>
#include <sstream>

#include "tcal/error.hpp"

namespace tcal {

TextPosition text_position(const std::string& text, std::size_t offset) {
  TextPosition p{1, 1};
  for (std::size_t i = 0; i < offset && i < text.size(); ++i) {
    if (text[i] == '\n') {
      ++p.line;
      p.column = 1;
    } else {
      ++p.column;
    }
  }
  return p;
}

TextPosition key_position(const std::string& text, const std::string& key) {
  const std::size_t at = text.find("\"" + key + "\"");
  return at == std::string::npos ? TextPosition{} : text_position(text, at);
}

nlohmann::json parse_json(const std::string& text, const std::string& source) {
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    const TextPosition p = text_position(text, e.byte > 0 ? e.byte - 1 : 0);
    std::string what = e.what();
    if (const auto at = what.find("syntax error"); at != std::string::npos) what = what.substr(at);
    throw InputError(source, p.line, p.column, "malformed JSON: " + what);
  } catch (const nlohmann::json::out_of_range& e) {
    // A number beyond double range ("number overflow parsing '1e999'"): the
    // exception has no position, so find the quoted token in the text.
    const std::string what = e.what();
    TextPosition p{};
    if (const auto a = what.find("parsing '"); a != std::string::npos) {
      const auto b = what.find('\'', a + 9);
      const std::string token = what.substr(a + 9, b == std::string::npos ? b : b - a - 9);
      if (const auto at = text.find(token); !token.empty() && at != std::string::npos)
        p = text_position(text, at);
    }
    throw InputError(source, p.line, p.column, "malformed JSON: number out of range");
  }
}

std::string read_text_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, 0, "cannot open file");
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json read_json_file(const std::string& path) {
  return parse_json(read_text_file(path), path);
}

}  // namespace tcal
