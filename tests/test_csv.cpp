#include <gtest/gtest.h>

#include <chrono>
#include <sstream>

#include "tcal/csv.hpp"
#include "tcal/error.hpp"
#include "tcal/sightings.hpp"

using namespace tcal;

namespace {
std::string error_of(const std::string& text, bool need_encoder = true) {
  std::istringstream in(text);
  try {
    read_sightings(in, "s.csv", {need_encoder, false, 0.0});
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
const std::string kHeader =
    "id,ins_heading_deg,ins_pitch_deg,ins_roll_deg,encoder_az_deg,encoder_el_deg,target_az_deg,"
    "target_el_deg\n";
}  // namespace

TEST(Csv, QuotedFieldsAndColumns) {
  std::istringstream in("a,b,c\n\"x,1\", 2 ,\"say \"\"hi\"\"\"\n");
  CsvReader r(in, "q.csv");
  CsvRow row;
  ASSERT_TRUE(r.next(row));
  EXPECT_EQ(row.fields[0], "x,1");
  EXPECT_EQ(r.number(row, 1), 2.0);
  EXPECT_EQ(row.fields[2], "say \"hi\"");
  EXPECT_EQ(row.columns[1], 7u);
  EXPECT_FALSE(r.next(row));
}

TEST(Csv, BomCrlfCommentsAndBlankLines) {
  std::istringstream in("\xEF\xBB\xBF# comment\r\nx,y\r\n\r\n# another\r\n1,+2.5e1\r\n");
  CsvReader r(in, "b.csv");
  EXPECT_EQ(r.header()[0], "x");
  CsvRow row;
  ASSERT_TRUE(r.next(row));
  EXPECT_EQ(row.line, 5u);
  EXPECT_EQ(r.number(row, 1), 25.0);
}

TEST(Csv, NumbersAreStrict) {
  std::istringstream in("x\nnan\ninf\n1.5x\n\n 3 \n1e999\n");
  CsvReader r(in, "n.csv");
  CsvRow row;
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(r.next(row));
    EXPECT_THROW(r.number(row, 0), InputError);
  }
  ASSERT_TRUE(r.next(row));
  EXPECT_EQ(r.number(row, 0), 3.0);
  ASSERT_TRUE(r.next(row));
  EXPECT_THROW(r.number(row, 0), InputError);
}

TEST(Csv, ErrorsNameFileLineAndColumn) {
  EXPECT_EQ(error_of(kHeader + "1,10,0,0,5,abc,1,2\n"),
            "s.csv:2:12: column 'encoder_el_deg': 'abc' is not a number");
  EXPECT_EQ(error_of(kHeader + "1,10,0,0,5,1,1\n"),
            "s.csv:2:15: row has 7 fields, the header has 8 (missing 'target_el_deg')");
  EXPECT_EQ(error_of(kHeader + "1,10,0,0,5,1,1,2,9\n"),
            "s.csv:2:18: row has 9 fields, the header has 8");
  EXPECT_EQ(error_of("a,b,a\n1,2,3\n"), "s.csv:1:5: duplicated column 'a' (first at column 1)");
  EXPECT_EQ(error_of(""), "s.csv: no header row (the file is empty or holds only comments)");
  EXPECT_EQ(error_of(kHeader), "s.csv: no data rows after the header");
  EXPECT_EQ(error_of(kHeader + "1,10,95,0,5,1,1,2\n"),
            "s.csv:2:6: column 'ins_pitch_deg': 95.000000 is outside [-90, 90]");
  EXPECT_EQ(error_of("ins_heading_deg,ins_pitch_deg\n1,2\n"),
            "s.csv:1: missing column 'ins_roll_deg'");
  EXPECT_EQ(error_of(kHeader + "\x01\xff\n"), "s.csv:2:2: not UTF-8 text (binary data?)");
  EXPECT_EQ(error_of(kHeader + "\"open\n"), "s.csv:2:1: unterminated quoted field");
}

TEST(Csv, SightingsAcceptOddButValidInput) {
  std::istringstream in(
      "extra,ins_roll_deg,ins_pitch_deg,ins_heading_deg,encoder_el_deg,encoder_az_deg\n"
      "keep,0,0,360,1,2\nkeep,0,0,-10,1,2\n");
  const auto s = read_sightings(in, "o.csv", {true, false, 0.0});
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0].attitude.heading_deg, 360.0);
  EXPECT_EQ(s[1].attitude.heading_deg, -10.0);
  EXPECT_EQ(s[0].id, "1");
  EXPECT_EQ(s[1].encoder->az_deg, 2.0);
  EXPECT_FALSE(s[0].target_n.has_value());
}

TEST(Csv, SightingsFromPositions) {
  std::istringstream in(
      "ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,"
      "target_lat_deg,target_lon_deg,target_h_m\n0,0,0,45,7,100,45.05,7.05,100\n");
  const auto s = read_sightings(in, "p.csv", {false, true, 0.0});
  ASSERT_TRUE(s[0].target_n.has_value());
  EXPECT_NEAR(s[0].target_n->az_deg, 35.325736618, 1e-8);
  EXPECT_NEAR(*s[0].range_m, 6812.1905, 1e-3);
}

TEST(Csv, WriterQuotesWhenNeeded) {
  std::ostringstream out;
  CsvWriter w(out);
  w.write_row({"a", "b,c", "d\"e"}, {"1"});
  EXPECT_EQ(out.str(), "a,\"b,c\",\"d\"\"e\",1\n");
  EXPECT_EQ(format_fixed(-1e-12, 6), "0.000000");
  EXPECT_EQ(format_fixed(-0.5, 3), "-0.500");
}

TEST(Csv, NumberSyntaxIsTheStrictOne) {
  const auto row = [](const std::string& el) { return kHeader + "1,10,0,0,5," + el + ",1,2\n"; };
  EXPECT_EQ(error_of(row("+-0.5")), "s.csv:2:12: column 'encoder_el_deg': '+-0.5' is not a number");
  EXPECT_EQ(error_of(row("0x10")), "s.csv:2:12: column 'encoder_el_deg': '0x10' is not a number");
  EXPECT_EQ(error_of(row("1e")), "s.csv:2:12: column 'encoder_el_deg': '1e' is not a number");
  EXPECT_EQ(error_of(row("-inf")), "s.csv:2:12: column 'encoder_el_deg': '-inf' is not finite");
  EXPECT_EQ(error_of(row("+0.5")), "");
}

TEST(Csv, HeadingAndHeightsAreRangeChecked) {
  EXPECT_EQ(error_of(kHeader + "1,1e300,0,0,5,1,1,2\n"),
            "s.csv:2:3: column 'ins_heading_deg': 1e+300 is outside [-360, 720]");
  EXPECT_EQ(error_of(kHeader + "1,720,0,0,5,1,1,2\n"), "");
  EXPECT_NE(error_of(kHeader + "1,-360.001,0,0,5,1,1,2\n"), "");
  const std::string pos =
      "ins_heading_deg,ins_pitch_deg,ins_roll_deg,vehicle_lat_deg,vehicle_lon_deg,vehicle_h_m,"
      "target_lat_deg,target_lon_deg,target_h_m\n";
  std::istringstream deep(pos + "0,0,0,45,7,-6400000,45.05,7.05,100\n");
  try {
    read_sightings(deep, "p.csv", {false, true, 0.0});
    FAIL() << "a height below the Earth's centre was accepted";
  } catch (const InputError& e) {
    EXPECT_EQ(std::string(e.what()),
              "p.csv:2:12: column 'vehicle_h_m': -6400000.000000 is outside [-12000, 10000000]");
  }
  std::istringstream high(pos + "0,0,0,45,7,100,45.05,7.05,1.5e7\n");
  EXPECT_THROW(read_sightings(high, "p.csv", {false, true, 0.0}), InputError);
}

TEST(Csv, Utf8IsStrict) {
  // Valid: 2-, 3- and 4-byte forms up to U+10FFFF.
  EXPECT_EQ(error_of(kHeader + "é€\xF4\x8F\xBF\xBF,10,0,0,5,1,1,2\n"), "");
  for (const char* bad : {"\xC0\xAF",           // overlong '/'
                          "\xE0\x80\xAF",       // overlong, 3 bytes
                          "\xF0\x80\x80\xAF",   // overlong, 4 bytes
                          "\xED\xA0\x80",       // U+D800, a surrogate
                          "\xED\xBF\xBF",       // U+DFFF
                          "\xF4\x90\x80\x80",   // U+110000
                          "\xF5\x80\x80\x80"})  // beyond
    EXPECT_EQ(error_of(kHeader + "x" + bad + ",10,0,0,5,1,1,2\n"),
              "s.csv:2:2: not UTF-8 text (binary data?)")
        << bad;
}

TEST(Csv, DuplicateColumnCheckIsNotQuadratic) {
  // 200000 distinct columns and a duplicate at the end: quadratic would be
  // 2e10 comparisons (minutes), a hash set is milliseconds.
  std::string header;
  for (int k = 0; k < 200000; ++k) {
    header += 'c';
    header += std::to_string(k);
    header += ',';
  }
  header += "c7\n";
  const auto t0 = std::chrono::steady_clock::now();
  std::istringstream in(header + "1\n");
  try {
    CsvReader r(in, "w.csv");
    FAIL() << "duplicate not found";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("duplicated column 'c7' (first at column 22)"),
              std::string::npos)
        << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 5.0);
}
