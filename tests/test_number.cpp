// The one number syntax of tcal's inputs.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>

#include "tcal/number.hpp"

namespace {

using tcal::NumberStatus;
using tcal::parse_integer;
using tcal::parse_number;

TEST(Number, AcceptsDecimalNumbers) {
  EXPECT_EQ(parse_number("12.5").value, 12.5);
  EXPECT_EQ(parse_number("-0.5").value, -0.5);
  EXPECT_EQ(parse_number("+2.5e1").value, 25.0);
  EXPECT_EQ(parse_number(".5").value, 0.5);
  EXPECT_EQ(parse_number("5.").value, 5.0);
  EXPECT_EQ(parse_number("1E-3").value, 1e-3);
  EXPECT_EQ(parse_number("-0").status, NumberStatus::ok);
}

TEST(Number, RefusesEverythingElse) {
  for (const char* bad : {"+-0.5", "-+0.5", "++1", "--1", "0x10", "0x1p3", "1e", "1e+", "1.5x",
                          " 1", "1 ", "1,5", "e5", ".", "-", "+", "1..2", "１"})
    EXPECT_EQ(parse_number(bad).status, NumberStatus::not_a_number) << bad;
  for (const char* inf : {"inf", "-inf", "+inf", "nan", "NaN", "infinity", "-nan"})
    EXPECT_EQ(parse_number(inf).status, NumberStatus::not_finite) << inf;
  EXPECT_EQ(parse_number("1e999").status, NumberStatus::out_of_range);
  EXPECT_EQ(parse_number("").status, NumberStatus::empty);
}

TEST(Number, Integers) {
  EXPECT_EQ(parse_integer("4294967295").value, 4294967295);
  EXPECT_EQ(parse_integer("+7").value, 7);
  EXPECT_EQ(parse_integer("-3").value, -3);
  for (const char* bad : {"2.5", "1e3", "0x10", "+-1", "7 ", "", "nan"})
    EXPECT_NE(parse_integer(bad).status, NumberStatus::ok) << bad;
  EXPECT_EQ(parse_integer("99999999999999999999").status, NumberStatus::out_of_range);
  EXPECT_EQ(parse_integer(std::to_string(std::numeric_limits<std::int64_t>::max())).value,
            std::numeric_limits<std::int64_t>::max());
}

}  // namespace
