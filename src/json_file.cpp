#include "tcal/json_file.hpp"

#include <sys/stat.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <unordered_set>
#include <vector>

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

namespace {

/// One pass over the text before nlohmann sees it: nesting depth (nlohmann
/// builds any depth, but copying or comparing a deep value recurses and
/// overflows the stack) and duplicate keys (nlohmann keeps the last value
/// silently), each reported where it occurs. Not a validator: a syntax
/// error is left to nlohmann's message.
void check_structure(const std::string& text, const std::string& source) {
  struct Frame {
    bool object;
    std::unordered_set<std::string> keys;
  };
  std::vector<Frame> stack;
  const std::size_t n = text.size();
  for (std::size_t i = 0; i < n; ++i) {
    const char c = text[i];
    if (c == '[' || c == '{') {
      if (stack.size() >= kMaxJsonDepth) {
        const TextPosition p = text_position(text, i);
        throw InputError(source, p.line, p.column,
                         "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
      }
      stack.push_back({c == '{', {}});
    } else if (c == ']' || c == '}') {
      if (!stack.empty()) stack.pop_back();
    } else if (c == '"') {
      const std::size_t start = i;
      bool escaped = false;
      for (++i; i < n && text[i] != '"'; ++i)
        if (text[i] == '\\') {
          escaped = true;
          ++i;
        }
      if (i >= n) return;  // unterminated: nlohmann says so
      std::size_t after = i + 1;
      while (after < n && (text[after] == ' ' || text[after] == '\t' || text[after] == '\n' ||
                           text[after] == '\r'))
        ++after;
      if (stack.empty() || !stack.back().object || after >= n || text[after] != ':') continue;
      std::string key = text.substr(start + 1, i - start - 1);
      if (escaped) {  // "a" and "\u0061" are the same key
        try {
          key = nlohmann::json::parse(text.substr(start, i - start + 1)).get<std::string>();
        } catch (const nlohmann::json::exception&) {
          continue;
        }
      }
      if (!stack.back().keys.insert(key).second) {
        const TextPosition p = text_position(text, start);
        throw InputError(source, p.line, p.column, "duplicate key '" + key + "'");
      }
    }
  }
}

}  // namespace

nlohmann::json parse_json(const std::string& text, const std::string& source) {
  if (text.size() > kMaxJsonBytes)
    throw InputError(source, 0, 0,
                     "JSON input larger than " + std::to_string(kMaxJsonBytes >> 20) + " MiB");
  check_structure(text, source);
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

std::ifstream open_input_file(const std::string& path) {
  // An ifstream opens a directory on Linux and then reads nothing, which
  // would be reported as an empty or malformed file.
  struct stat st {};
  if (::stat(path.c_str(), &st) == 0 && S_ISDIR(st.st_mode))
    throw InputError(path, 0, 0, "is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, 0, std::string("cannot open file: ") + std::strerror(errno));
  return in;
}

std::string read_text_file(const std::string& path) {
  std::ifstream in = open_input_file(path);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

nlohmann::json read_json_file(const std::string& path) {
  return parse_json(read_text_file(path), path);
}

}  // namespace tcal
