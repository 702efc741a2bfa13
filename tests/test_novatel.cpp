// NovAtel OEM ASCII INSPVAA / INSPVASA (novatel.hpp). Field lists: NovAtel
// OEM7 Commands and Logs Reference Manual, logs INSPVA and INSPVAS, and the
// ASCII message structure; CRC: the manual's "32-Bit CRC" algorithm,
// written again here bit by bit.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <string>

#include "tcal/angle.hpp"
#include "tcal/novatel.hpp"
#include "tcal/rotation.hpp"
#include "tcal/utc_time.hpp"

namespace tcal::novatel {
namespace {

// The manual's CRC32Value / CalculateBlockCRC32, bit by bit (no table).
std::uint32_t crc_bitwise(const std::string& s) {
  std::uint32_t crc = 0;
  for (unsigned char c : s) {
    std::uint32_t v = (crc ^ c) & 0xFFu;
    for (int j = 8; j > 0; --j) v = (v & 1u) ? (v >> 1) ^ 0xEDB88320u : v >> 1;
    crc = (crc >> 8) ^ v;
  }
  return crc;
}

std::string framed(char sync, const std::string& body) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "*%08x", crc_bitwise(body));
  return std::string(1, sync) + body + buf;
}

// Published sentences with their CRCs: the INSPVAA example of the NovAtel
// SPAN manual as used in the tests of swri-robotics/novatel_gps_driver
// (novatel_gps_driver/test/parser_tests.cpp), and the one in the tests of
// the UDRI THOSE NovAtel asset (TestMessageReaderImpl.java).
const char* kPublished1 =
    "#INSPVAA,COM1,0,31.0,FINESTEERING,1264,144088.000,02040000,5615,1541;1264,144088.002284950,"
    "51.116827527,-114.037738908,401.191547167,354.846489850,108.429407241,-10.837482850,"
    "1.116219952,-3.476059035,7.372686190,INS_ALIGNMENT_COMPLETE*a2913d36\r\n";
const char* kPublished2 =
    "#INSPVAA,COM1,0,48.5,FINESTEERING,1702,47.848,00000000,ddae,7053;1702,221725.999755000,"
    "28.111270808,-80.624022245,-20.775880711,-63.661527253,39.651102732,-0.000502600,"
    "-0.782552644,0.238876476,148.083596481,INS_SOLUTION_GOOD*b1967880";

TEST(Novatel, PublishedCrcsAndFields) {
  const auto r = parse_line(kPublished1);
  ASSERT_EQ(r.status, Status::ok) << r.problem;
  EXPECT_EQ(r.inspva->week, 1264);
  EXPECT_DOUBLE_EQ(r.inspva->seconds_of_week, 144088.002284950);
  EXPECT_DOUBLE_EQ(r.inspva->lat_deg, 51.116827527);
  EXPECT_DOUBLE_EQ(r.inspva->height_m, 401.191547167);
  EXPECT_DOUBLE_EQ(r.inspva->roll_deg, 1.116219952);
  EXPECT_DOUBLE_EQ(r.inspva->pitch_deg, -3.476059035);
  EXPECT_DOUBLE_EQ(r.inspva->azimuth_deg, 7.372686190);
  EXPECT_TRUE(r.inspva->attitude_valid());
  const auto r2 = parse_line(kPublished2);
  ASSERT_EQ(r2.status, Status::ok) << r2.problem;
  EXPECT_EQ(r2.inspva->status, "INS_SOLUTION_GOOD");
  const std::string body(kPublished2 + 1, std::string(kPublished2).rfind('*') - 1);
  EXPECT_EQ(crc32(body), 0xb1967880u);
  EXPECT_EQ(crc32(body), crc_bitwise(body));
}

// zlib's CRC-32 as NovAtel's: the bitwise definition on every length from
// 0 to 300 bytes of every byte value, and on a megabyte.
TEST(Novatel, CrcIsTheManualsOnAnyBytes) {
  EXPECT_EQ(crc32(""), 0u);
  std::string data;
  for (int k = 0; k < 300; ++k) {
    EXPECT_EQ(crc32(data), crc_bitwise(data)) << k;
    data += static_cast<char>((k * 151 + 7) & 0xFF);
  }
  std::string big(1 << 20, '\0');
  for (std::size_t k = 0; k < big.size(); ++k) big[k] = static_cast<char>((k * 2654435761u) >> 13);
  EXPECT_EQ(crc32(big), crc_bitwise(big));
}

TEST(Novatel, ShortHeaderAndUtc) {
  const std::string line =
      framed('%',
             "INSPVASA,2200,302400.000;2200,302400.010000000,43.880000000,125.350000000,220.5,"
             "1.0,2.0,0.1,-1.5,2.25,359.5,INS_SOLUTION_GOOD");
  const auto r = parse_line(line);
  ASSERT_EQ(r.status, Status::ok) << r.problem;
  EXPECT_EQ(r.type, "INSPVASA");
  // Week 2200 + 302400.01 s GPS, 18 leap seconds.
  const std::int64_t gps_epoch = days_from_civil(1980, 1, 6) * 86400 * kNsPerS;
  EXPECT_EQ(r.inspva->utc_ns(), gps_epoch + (2200LL * 604800 + 302400 - 18) * kNsPerS + 10'000'000);
}

TEST(Novatel, CorruptAndOther) {
  std::string bad = kPublished1;
  bad[100] = bad[100] == '1' ? '2' : '1';
  EXPECT_EQ(parse_line(bad).problem, "bad CRC");
  EXPECT_EQ(parse_line(std::string(kPublished1).substr(0, 120)).problem, "no CRC");
  EXPECT_EQ(parse_line(std::string(kPublished1).substr(0, 120)).type, "INSPVAA");
  EXPECT_EQ(parse_line(framed('#',
                              "INSPVAA,COM1,0,31.0,FINESTEERING,1264,144088.000,02040000,5615,"
                              "1541;1264,144088.0,51.1,-114.0,401.1"))
                .problem,
            "wrong number of fields");
  EXPECT_EQ(
      parse_line(framed('#', "BESTPOSA,COM1,0,31.0,FINESTEERING,1264,144088.000,0,0,0;x")).status,
      Status::unsupported);
  const auto aligning =
      parse_line(framed('#',
                        "INSPVAA,COM1,0,54.5,FINESTEERING,1748,502500.800,00000000,5615,4674;1748,"
                        "502500.794775700,0,0,0,0,0,0,0,0,0,INS_ALIGNING"));
  ASSERT_EQ(aligning.status, Status::ok);
  EXPECT_FALSE(aligning.inspva->attitude_valid());
}

// number.hpp's one syntax in every field (the CSV reader's): one sign, no
// second one, no hexadecimal, nothing not finite; the week a whole number.
TEST(Novatel, OneNumberSyntax) {
  auto with = [](const std::string& week, const std::string& roll) {
    return parse_line(framed('%', "INSPVASA,2200,302400.000;" + week +
                                      ",302400.010000000,43.88,125.35,220.5,1.0,2.0,0.1," + roll +
                                      ",2.25,359.5,INS_SOLUTION_GOOD"));
  };
  ASSERT_EQ(with("2200", "-1.5").status, Status::ok);
  EXPECT_DOUBLE_EQ(with("2200", "+1.5").inspva->roll_deg, 1.5);
  EXPECT_DOUBLE_EQ(with("2200", "-.5e1").inspva->roll_deg, -5.0);
  EXPECT_EQ(with("+2200", "1.5").inspva->week, 2200);
  for (const char* bad :
       {"+-1.5", "-+1.5", "++1.5", "0x10", "1e", "1.5x", "nan", "inf", "", " 1.5"})
    EXPECT_EQ(with("2200", bad).problem, "bad number in field 9") << bad;
  for (const char* bad : {"+-2200", "2200.0", "2.2e3", "0x898", "-1", "10001", ""})
    EXPECT_EQ(with(bad, "1.5").problem, "bad GPS week") << bad;
}

// NovAtel's own definition, built with active right-handed rotations: from
// local level (ENU) to the SPAN vehicle frame (X right, Y forward, Z up),
// azimuth is a left-handed (clockwise) turn about z, then pitch a
// right-handed turn about x, then roll a right-handed turn about y. The
// columns of R are the vehicle axes in ENU. SPEC's T_n_i with H = azimuth,
// P = pitch, R = roll must be Rᵀ.
TEST(Novatel, AttitudeConventionIsSpecSection1) {
  for (const double az : {0.0, 37.0, 200.0})
    for (const double pitch : {-8.0, 0.0, 5.0})
      for (const double roll : {-12.0, 0.0, 3.0}) {
        const Eigen::Matrix3d R = (Eigen::AngleAxisd(-deg_to_rad(az), Eigen::Vector3d::UnitZ()) *
                                   Eigen::AngleAxisd(deg_to_rad(pitch), Eigen::Vector3d::UnitX()) *
                                   Eigen::AngleAxisd(deg_to_rad(roll), Eigen::Vector3d::UnitY()))
                                      .toRotationMatrix();
        const Eigen::Matrix3d T = T_n_i_from_attitude({az, pitch, roll});
        EXPECT_LT((T - R.transpose()).cwiseAbs().maxCoeff(), 1e-14);
      }
  // Signs in words: positive roll puts the right side (+X) down, positive
  // pitch the nose (+Y) up.
  const Eigen::Matrix3d Tr = T_n_i_from_attitude({0, 0, 10});
  EXPECT_LT((Tr.transpose() * Eigen::Vector3d::UnitX()).z(), 0);
  const Eigen::Matrix3d Tp = T_n_i_from_attitude({0, 10, 0});
  EXPECT_GT((Tp.transpose() * Eigen::Vector3d::UnitY()).z(), 0);
}

}  // namespace
}  // namespace tcal::novatel
