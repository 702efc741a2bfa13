// JSON input limits: depth, duplicate keys, size, directories, positions.
#include <gtest/gtest.h>

#include <filesystem>
#include <string>

#include "tcal/error.hpp"
#include "tcal/json_file.hpp"

namespace {

std::string message_of(const std::string& text) {
  try {
    tcal::parse_json(text, "f.json");
  } catch (const tcal::InputError& e) {
    return e.what();
  }
  return "accepted";
}

TEST(JsonFile, DeepNestingIsAnInputErrorNotACrash) {
  // 200000 '[' used to parse and then overflow the stack when copied.
  const std::string deep = "{\n  \"x\": " + std::string(200000, '[');
  EXPECT_EQ(message_of(deep), "f.json:2:71: JSON nested deeper than 64 levels");
  // Exactly the limit is fine: 64 levels, the object being the first.
  const std::string ok = "{\"x\":" + std::string(63, '[') + std::string(63, ']') + "}";
  EXPECT_EQ(tcal::parse_json(ok, "f.json")["x"].size(), 1u);
  EXPECT_NE(message_of("{\"x\":" + std::string(64, '[') + std::string(64, ']') + "}"), "accepted");
  // Brackets inside strings are text, not nesting.
  EXPECT_EQ(tcal::parse_json("{\"x\":\"" + std::string(1000, '[') + "\"}", "f.json")["x"]
                .get<std::string>()
                .size(),
            1000u);
}

TEST(JsonFile, DuplicateKeyNamesItsLineAndColumn) {
  EXPECT_EQ(message_of("{\"a\": 1,\n \"b\": 2,\n   \"a\": 3}"), "f.json:3:4: duplicate key 'a'");
  // In a nested object too, and written with an escape.
  EXPECT_EQ(message_of("{\"o\": {\"k\": 1, \"\\u006b\": 2}}"), "f.json:1:16: duplicate key 'k'");
  // The same key in different objects, or as a string value, is fine.
  EXPECT_EQ(
      tcal::parse_json("{\"a\": {\"a\": \"a\"}, \"b\": [{\"a\": 1}, {\"a\": 2}]}", "f.json").size(),
      2u);
  // A quote escaped inside a key does not end it.
  EXPECT_EQ(message_of("{\"q\\\"\": 1, \"q\\\"\": 2}"), "f.json:1:12: duplicate key 'q\"'");
}

TEST(JsonFile, SyntaxErrorsStillLocated) {
  EXPECT_EQ(message_of("{\"a\": 1,\n}").rfind("f.json:2:1: malformed JSON", 0), 0u);
  EXPECT_EQ(message_of("{\"a\": \"open").rfind("f.json:1:", 0), 0u);
}

TEST(JsonFile, TooLargeIsRefused) {
  const std::string big(tcal::kMaxJsonBytes + 1, ' ');
  EXPECT_EQ(message_of(big), "f.json: JSON input larger than 64 MiB");
}

TEST(JsonFile, DirectoryIsNamedAsSuch) {
  const std::string dir = std::filesystem::temp_directory_path().string();
  try {
    tcal::read_json_file(dir);
    FAIL() << "a directory was read";
  } catch (const tcal::InputError& e) {
    EXPECT_EQ(std::string(e.what()), dir + ": is a directory");
  }
}

}  // namespace
