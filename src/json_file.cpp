#include "tcal/json_file.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <unordered_set>
#include <vector>

#include "tcal/error.hpp"
#include "tcal/input_file.hpp"
#include "tcal/options.hpp"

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

std::string pointer_token(const std::string& key) {
  std::string out;
  for (char c : key) {
    if (c == '~')
      out += "~0";
    else if (c == '/')
      out += "~1";
    else
      out += c;
  }
  return out;
}

/// One pass over the text before nlohmann sees it: nesting depth (nlohmann
/// builds any depth, but copying or comparing a deep value recurses and
/// overflows the stack) and duplicate keys (nlohmann keeps the last value
/// silently), each reported where it occurs; and, when asked, where every
/// key is. Not a validator: a syntax error is left to nlohmann's message.
void check_structure(const std::string& text, const std::string& source,
                     JsonKeyPositions* positions) {
  struct Frame {
    bool object;
    std::string pointer;  // of this container
    std::unordered_set<std::string> keys;
    std::string last_key;
    std::size_t index = 0;  // arrays: of the current element
  };
  std::vector<Frame> stack;
  const std::size_t n = text.size();
  std::size_t line = 1, line_start = 0;  // the position, kept as we go
  const auto here = [&](std::size_t at) { return TextPosition{line, at - line_start + 1}; };
  for (std::size_t i = 0; i < n; ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      line_start = i + 1;
    } else if (c == '[' || c == '{') {
      if (stack.size() >= kMaxJsonDepth) {
        const TextPosition p = here(i);
        throw InputError(source, p.line, p.column,
                         "JSON nested deeper than " + std::to_string(kMaxJsonDepth) + " levels");
      }
      std::string pointer;
      if (!stack.empty())
        pointer = stack.back().pointer + "/" +
                  (stack.back().object ? pointer_token(stack.back().last_key)
                                       : std::to_string(stack.back().index));
      stack.push_back({c == '{', std::move(pointer), {}, {}, 0});
    } else if (c == ']' || c == '}') {
      if (!stack.empty()) stack.pop_back();
    } else if (c == ',') {
      if (!stack.empty() && !stack.back().object) ++stack.back().index;
    } else if (c == '"') {
      const std::size_t start = i;
      const TextPosition at = here(i);
      bool escaped = false;
      for (++i; i < n && text[i] != '"'; ++i) {
        if (text[i] == '\\') {
          escaped = true;
          ++i;
        }
      }
      if (i >= n) return;  // unterminated: nlohmann says so
      std::size_t after = i + 1;
      while (after < n && (text[after] == ' ' || text[after] == '\t' || text[after] == '\n' ||
                           text[after] == '\r'))
        ++after;  // a look-ahead: the loop still counts those line breaks
      if (stack.empty() || !stack.back().object || after >= n || text[after] != ':') continue;
      std::string key = text.substr(start + 1, i - start - 1);
      if (escaped) {  // "a" and "\u0061" are the same key
        try {
          key = nlohmann::json::parse(text.substr(start, i - start + 1)).get<std::string>();
        } catch (const nlohmann::json::exception&) {
          continue;
        }
      }
      if (!stack.back().keys.insert(key).second)
        throw InputError(source, at.line, at.column, "duplicate key '" + key + "'");
      if (positions) (*positions)[stack.back().pointer + "/" + pointer_token(key)] = at;
      stack.back().last_key = std::move(key);
    }
  }
}

}  // namespace

nlohmann::json parse_json(const std::string& text, const std::string& source,
                          JsonKeyPositions* positions) {
  if (text.size() > kMaxJsonBytes)
    throw InputError(source, 0, 0,
                     "JSON input larger than " + std::to_string(kMaxJsonBytes >> 20) + " MiB");
  check_structure(text, source, positions);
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

nlohmann::json read_json_file(const std::string& path, JsonKeyPositions* positions) {
  return parse_json(read_text_file(path), path, positions);
}

void JsonChecker::fail(const std::string& pointer, const std::string& message) const {
  std::string p = pointer;
  while (!p.empty()) {
    if (const auto it = positions_.find(p); it != positions_.end())
      throw InputError(source_, it->second.line, it->second.column, message);
    p.erase(p.rfind('/'));
  }
  throw InputError(source_, 0, 0, message);
}

void JsonChecker::expect_keys(const nlohmann::json& j, const std::string& pointer,
                              std::initializer_list<std::string_view> known) const {
  const std::string where = pointer.empty() ? "" : " in '" + pointer.substr(1) + "'";
  if (!j.is_object()) fail(pointer, "expected an object" + where);
  for (const auto& [key, value] : j.items()) {
    bool ok = false;
    for (const std::string_view k : known) ok = ok || key == k;
    if (ok) continue;
    const std::string hint = closest_key(key, known);
    fail(pointer + "/" + pointer_token(key),
         "unknown key '" + key + "'" + where +
             (hint.empty() ? "" : " (did you mean '" + hint + "'?)"));
  }
}

namespace {
std::string bound_text(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}
}  // namespace

double JsonChecker::number(const nlohmann::json& j, const std::string& pointer,
                           const std::string& key, double def, double lo, double hi) const {
  if (!j.contains(key)) return def;
  const std::string at = pointer + "/" + pointer_token(key);
  const nlohmann::json& v = j[key];
  if (!v.is_number()) fail(at, "'" + key + "' must be a number");
  const double x = v.get<double>();
  if (const std::string why = range_problem(x, {lo, hi}); !why.empty())
    fail(at, "'" + key + "': " + why);
  return x;
}

std::int64_t JsonChecker::integer(const nlohmann::json& j, const std::string& pointer,
                                  const std::string& key, std::int64_t def, std::int64_t lo,
                                  std::int64_t hi) const {
  if (!j.contains(key)) return def;
  const std::string at = pointer + "/" + pointer_token(key);
  const nlohmann::json& v = j[key];
  if (!v.is_number()) fail(at, "'" + key + "' must be a whole number");
  std::int64_t x = 0;
  if (v.is_number_unsigned()) {
    const auto u = v.get<std::uint64_t>();
    if (u > static_cast<std::uint64_t>(hi))
      fail(at, "'" + key + "': " + std::to_string(u) + " is outside [" + std::to_string(lo) + ", " +
                   std::to_string(hi) + "]");
    x = static_cast<std::int64_t>(u);
  } else if (v.is_number_integer()) {
    x = v.get<std::int64_t>();
  } else {
    const double d = v.get<double>();
    if (d != std::floor(d)) fail(at, "'" + key + "': " + bound_text(d) + " is not a whole number");
    if (!(d >= static_cast<double>(lo) && d <= static_cast<double>(hi)))
      fail(at, "'" + key + "': " + bound_text(d) + " is outside [" + std::to_string(lo) + ", " +
                   std::to_string(hi) + "]");
    x = static_cast<std::int64_t>(d);
  }
  if (x < lo || x > hi)
    fail(at, "'" + key + "': " + std::to_string(x) + " is outside [" + std::to_string(lo) + ", " +
                 std::to_string(hi) + "]");
  return x;
}

nlohmann::json JsonChecker::object(const nlohmann::json& j, const std::string& pointer,
                                   const std::string& key) const {
  if (!j.contains(key)) return nlohmann::json::object();
  if (!j[key].is_object())
    fail(pointer + "/" + pointer_token(key), "'" + key + "' must be an object");
  return j[key];
}

}  // namespace tcal
