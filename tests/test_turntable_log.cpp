// Turntable log and tracker-offset correction (turntable_log.hpp).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <random>
#include <sstream>
#include <vector>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/turntable_log.hpp"
#include "tcal/utc_time.hpp"
#include "test_support.hpp"

namespace tcal {
namespace {

// Independent construction of the LOS frame in t from its definition
// (SPEC 5.1): y along the LOS u(A, E), x along the elevation axis (the t X
// axis turned by the azimuth, clockwise: (cos A, −sin A, 0)), z = x × y.
AzElDeg by_basis(const AzElDeg& enc, double x_deg, double y_deg) {
  const double A = deg_to_rad(enc.az_deg), x = deg_to_rad(x_deg), y = deg_to_rad(y_deg);
  const Eigen::Vector3d ex(std::cos(A), -std::sin(A), 0.0);
  const Eigen::Vector3d ey = direction_from_azel(enc);
  const Eigen::Vector3d ez = ex.cross(ey);
  const Eigen::Vector3d d =
      std::cos(y) * std::sin(x) * ex + std::cos(y) * std::cos(x) * ey + std::sin(y) * ez;
  return azel_from_direction(d);
}

TEST(TurntableLog, TrackerOffsetMatchesIndependentFrame) {
  std::mt19937_64 rng(test::kSeed);
  for (int k = 0; k < 500; ++k) {
    const AzElDeg enc{test::uniform(rng, 0, 360), test::uniform(rng, -30, 80)};
    const double x = test::uniform(rng, -2, 2), y = test::uniform(rng, -2, 2);
    const AzElDeg a = correct_for_tracker(enc, x, y), b = by_basis(enc, x, y);
    EXPECT_NEAR(azimuth_difference_deg(a.az_deg, b.az_deg), 0.0, 1e-10);
    EXPECT_NEAR(a.el_deg, b.el_deg, 1e-10);
  }
}

TEST(TurntableLog, TrackerOffsetClosedForms) {
  // y alone adds to the elevation; x alone turns about the LOS frame's z:
  // sin(A' − A) cos E' = ... small offsets: A' ≈ A + x / cos E.
  const AzElDeg up = correct_for_tracker({30, 10}, 0.0, 0.5);
  EXPECT_NEAR(up.az_deg, 30.0, 1e-12);
  EXPECT_NEAR(up.el_deg, 10.5, 1e-12);
  const AzElDeg right = correct_for_tracker({30, 60}, 0.01, 0.0);
  EXPECT_NEAR(right.az_deg, 30.0 + 0.01 / std::cos(deg_to_rad(60)), 1e-7);
  EXPECT_GT(right.az_deg, 30.0);  // to the right of the boresight = larger azimuth
  // Exact: for x alone, sin E' = cos x sin E.
  const AzElDeg big = correct_for_tracker({0, 40}, 5.0, 0.0);
  EXPECT_NEAR(std::sin(deg_to_rad(big.el_deg)),
              std::cos(deg_to_rad(5.0)) * std::sin(deg_to_rad(40.0)), 1e-14);
  EXPECT_NEAR(correct_for_tracker({359.99, 0}, 0.02, 0).az_deg, 0.01, 1e-9);
}

TEST(TurntableLog, ReadsRowsAndCountsCorrupt) {
  std::istringstream in(
      "time_utc,encoder_az_deg,encoder_el_deg,tracker_x_deg,tracker_y_deg,locked,target\n"
      "2027-01-01T00:00:00.005Z,10,5,0.01,-0.02,1,T1\n"
      "2027-01-01T00:00:00.015Z,10.1,5,,,0,T1\n"
      "2027-01-01T00:00:00.025Z,10.2,abc,0,0,1,T1\n"
      "not a time,10.2,5,0,0,1,T1\n"
      "2027-01-01T00:00:00.035Z,10.3,5,0,0,2,T1\n"
      "2027-01-01T00:00:00.045Z,10.4,5,0,0\n"
      "2027-01-01T00:00:00.055Z,10.5,5,0,0,1,T2\n");
  TurntableLogReader r(in, "tt.csv");
  EXPECT_TRUE(r.has_tracker());
  CsvRow row;
  TurntableSample s;
  ASSERT_TRUE(r.next(row, s));
  EXPECT_EQ(s.t_utc_ns, days_from_civil(2027, 1, 1) * 86400 * kNsPerS + 5'000'000);
  EXPECT_DOUBLE_EQ(*s.tracker_y_deg, -0.02);
  EXPECT_TRUE(s.locked);
  ASSERT_TRUE(r.next(row, s));
  EXPECT_FALSE(s.locked);
  EXPECT_FALSE(s.tracker_x_deg);
  ASSERT_TRUE(r.next(row, s));
  EXPECT_EQ(s.target, "T2");
  EXPECT_FALSE(r.next(row, s));
  EXPECT_EQ(r.rows_read(), 7u);
  EXPECT_EQ(r.corrupt_total(), 4u);
  EXPECT_EQ(r.corrupt().at("bad encoder reading"), 1u);
  EXPECT_EQ(r.corrupt().at("bad time_utc"), 1u);
  EXPECT_EQ(r.corrupt().at("bad locked flag"), 1u);
  EXPECT_EQ(r.corrupt().at("malformed row"), 1u);
  EXPECT_EQ(r.first_problem(), "4:31: bad encoder reading");
}

// Rows at 100 Hz from 2027-01-01T00:00:00.005, in the order `order`
// gives (index → row k), row `late` (when ≥ 0) a day late.
std::string tt_log(const std::vector<int>& order, int late = -1) {
  std::string text = "time_utc,encoder_az_deg,encoder_el_deg\n";
  for (const int k : order) {
    const std::int64_t t = *parse_iso8601_utc("2027-01-01T00:00:00.005Z") + k * 10'000'000LL +
                           (k == late ? 86400 * kNsPerS : 0);
    text += format_iso8601_utc(t, 3) + "," + std::to_string(k % 360) + ",5\n";
  }
  return text;
}

std::vector<int> in_order(int n) {
  std::vector<int> v(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) v[static_cast<std::size_t>(k)] = k;
  return v;
}

// Issue 25: a row a day late is that row's loss alone (it used to cost the
// 800 rows after it); rows shuffled within the tolerance all pass.
TEST(TurntableLog, RowFarFromItsNeighboursCostsOnlyItself) {
  for (const int late : {0, 100, 899}) {
    std::istringstream in(tt_log(in_order(900), late));
    TurntableLogReader r(in, "tt.csv");
    CsvRow row;
    TurntableSample s;
    std::size_t n = 0;
    std::int64_t prev = 0;
    while (r.next(row, s)) {
      EXPECT_TRUE(n == 0 || s.t_utc_ns > prev);
      prev = s.t_utc_ns;
      ++n;
    }
    EXPECT_EQ(n, 899u) << late;
    EXPECT_EQ(r.corrupt().at("time stamp far from its neighbours"), 1u);
    EXPECT_EQ(r.first_problem(),
              std::to_string(late + 2) + ":1: time stamp far from its neighbours");
  }
  std::vector<int> shuffled = in_order(900);
  std::mt19937_64 rng(test::kSeed);
  for (std::size_t k = 0; k + 100 <= shuffled.size(); k += 100)  // within 1 s blocks
    std::shuffle(shuffled.begin() + static_cast<std::ptrdiff_t>(k),
                 shuffled.begin() + static_cast<std::ptrdiff_t>(k + 100), rng);
  std::istringstream in(tt_log(shuffled));
  TurntableLogReader r(in, "tt.csv");
  CsvRow row;
  TurntableSample s;
  std::size_t n = 0;
  while (r.next(row, s)) ++n;
  EXPECT_EQ(n, 900u);
  EXPECT_EQ(r.corrupt_total(), 0u) << r.first_problem();
}

// Rows at 100 Hz as tt_log(), in order, row `bad` moved by `shift_ns`.
std::string tt_log_shifted(int n, int bad, std::int64_t shift_ns) {
  std::string text = "time_utc,encoder_az_deg,encoder_el_deg\n";
  for (int k = 0; k < n; ++k) {
    const std::int64_t t = *parse_iso8601_utc("2027-01-01T00:00:00.005Z") + k * 10'000'000LL +
                           (k == bad ? shift_ns : 0);
    text += format_iso8601_utc(t, 3) + "," + std::to_string(k % 360) + ",5\n";
  }
  return text;
}

// bench/bench_corrupt_lines.sh case 7c: one row stamped 1.503 s late (or
// early), within the 2 s that rows may be out of order, among rows in
// order, is out of place with both the rows before and after it: dropped
// alone and counted as a time stamp far from its neighbours, like a row a
// day late. (It used to be written at its wrong time, with that instant's
// attitude, counted nowhere.) The first row late the same; the last row
// early is taken (nothing after it shows the rows in order there).
TEST(TurntableLog, RowOutOfPlaceWithinTheToleranceCostsOnlyItself) {
  for (const auto& [bad, shift_ns] : std::vector<std::pair<int, std::int64_t>>{
           {400, 1'503'000'000}, {400, -1'503'000'000}, {0, 1'503'000'000},
           {400, 300'000'000}}) {
    std::istringstream in(tt_log_shifted(900, bad, shift_ns));
    TurntableLogReader r(in, "tt.csv");
    CsvRow row;
    TurntableSample s;
    std::size_t n = 0;
    std::int64_t prev = 0;
    while (r.next(row, s)) {
      EXPECT_TRUE(n == 0 || s.t_utc_ns > prev) << bad << " " << shift_ns << " row " << row.line;
      prev = s.t_utc_ns;
      ++n;
    }
    EXPECT_EQ(n, 899u) << bad << " " << shift_ns;
    EXPECT_EQ(r.corrupt_total(), 1u);
    EXPECT_EQ(r.first_problem(),
              std::to_string(bad + 2) + ":1: time stamp far from its neighbours");
  }
}

// Rows genuinely reordered within the tolerance are taken as they are (as
// documented), none counted: a pair swapped, a chunk of 10 rows written
// after the 10 that follow it, 20 rows in descending order, and a row of
// a gap resumed.
TEST(TurntableLog, ReorderedChunksWithinTheToleranceAreTaken) {
  std::vector<int> swapped = in_order(900);
  std::swap(swapped[400], swapped[401]);
  std::vector<int> moved = in_order(900);
  std::rotate(moved.begin() + 400, moved.begin() + 410, moved.begin() + 420);
  std::vector<int> reversed = in_order(900);
  std::reverse(reversed.begin() + 400, reversed.begin() + 420);
  for (const auto* order : {&swapped, &moved, &reversed}) {
    std::istringstream in(tt_log(*order));
    TurntableLogReader r(in, "tt.csv");
    CsvRow row;
    TurntableSample s;
    std::vector<std::int64_t> times;
    while (r.next(row, s)) times.push_back(s.t_utc_ns);
    EXPECT_EQ(times.size(), 900u);
    EXPECT_EQ(r.corrupt_total(), 0u) << r.first_problem();
  }
  // Rows resuming 1.5 s after the last: a gap, not an outlier.
  std::string text = "time_utc,encoder_az_deg,encoder_el_deg\n";
  for (int k = 0; k < 400; ++k)
    text += format_iso8601_utc(*parse_iso8601_utc("2027-01-01T00:00:00.005Z") +
                                   k * 10'000'000LL + (k >= 200 ? 1'500'000'000LL : 0),
                               3) +
            ",1,5\n";
  std::istringstream in(text);
  TurntableLogReader r(in, "tt.csv");
  CsvRow row;
  TurntableSample s;
  std::size_t n = 0;
  while (r.next(row, s)) ++n;
  EXPECT_EQ(n, 400u);
  EXPECT_EQ(r.corrupt_total(), 0u);
}

// A log in descending order is refused at the first row beyond the
// tolerance, naming where the rows began to go back (it used to lose 799
// of 900 rows silently).
TEST(TurntableLog, ReversedLogIsRefused) {
  std::vector<int> rev = in_order(900);
  std::reverse(rev.begin(), rev.end());
  std::istringstream in(tt_log(rev));
  TurntableLogReader r(in, "tt.csv");
  CsvRow row;
  TurntableSample s;
  std::size_t n = 0;
  try {
    while (r.next(row, s)) ++n;
    FAIL();
  } catch (const InputError& e) {
    const std::string what = e.what();
    // Rows 10 ms apart: line 203 is 2.01 s before line 2.
    EXPECT_EQ(e.line(), 203u) << what;
    EXPECT_NE(what.find("not in time order"), std::string::npos) << what;
    EXPECT_NE(what.find("from line 3 on"), std::string::npos) << what;
  }
  EXPECT_EQ(n, 201u);
}

// Second 60 of a leap second is its own instants, in order; years whose
// nanoseconds overflow are refused by name.
TEST(TurntableLog, LeapSecondRowsAndOutOfRangeYears) {
  std::istringstream in(
      "time_utc,encoder_az_deg,encoder_el_deg\n"
      "2016-12-31T23:59:59.5Z,1,5\n2016-12-31T23:59:60.0Z,2,5\n2016-12-31T23:59:60.5Z,3,5\n"
      "2017-01-01T00:00:00.0Z,4,5\n2300-01-01T00:00:00.5Z,5,5\n2017-01-01T00:00:00.5Z,6,5\n");
  TurntableLogReader r(in, "tt.csv");
  CsvRow row;
  TurntableSample s;
  std::vector<std::int64_t> t;
  while (r.next(row, s)) t.push_back(s.t_utc_ns);
  ASSERT_EQ(t.size(), 5u);
  for (std::size_t k = 1; k < t.size(); ++k) EXPECT_EQ(t[k] - t[k - 1], 500'000'000LL) << k;
  EXPECT_EQ(r.corrupt().at("time_utc outside the years 1970..2261"), 1u);
}

TEST(TurntableLog, HeaderErrorsAndTargets) {
  std::istringstream no_el("time_utc,encoder_az_deg\n");
  EXPECT_THROW(TurntableLogReader(no_el, "a.csv"), InputError);
  std::istringstream half("time_utc,encoder_az_deg,encoder_el_deg,tracker_x_deg\n");
  EXPECT_THROW(TurntableLogReader(half, "b.csv"), InputError);
  std::istringstream t(
      "target,target_az_deg,target_el_deg,target_lat_deg,target_lon_deg,target_h_m\n"
      "T1,10,1,,,\nT2,,,43.8,125.2,300\n");
  const auto table = read_target_table(t, "targets.csv");
  ASSERT_EQ(table.size(), 2u);
  EXPECT_DOUBLE_EQ(table.at("T1").azel->az_deg, 10.0);
  EXPECT_DOUBLE_EQ(table.at("T2").position->h_m, 300.0);
  std::istringstream dup("target,target_az_deg,target_el_deg\nT1,1,1\nT1,2,2\n");
  EXPECT_THROW((void)read_target_table(dup, "d.csv"), InputError);
}

}  // namespace
}  // namespace tcal
