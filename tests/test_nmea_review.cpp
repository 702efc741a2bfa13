// Reviewer's proposed tests for the NMEA reading of issue 26 (review of
// 7e6583d..7df7b2d). Each is DISABLED_: it fails on the reviewed code and
// shows one finding of the review report; enable it with the fix. Run them
// with --gtest_also_run_disabled_tests --gtest_filter='*Review*'.
// Checksums are computed here independently (std::accumulate XOR).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <numeric>
#include <sstream>
#include <stdexcept>
#include <streambuf>
#include <string>

#include "tcal/ins_log.hpp"
#include "tcal/nmea.hpp"
#include "tcal/utc_time.hpp"
#include "nmea_test_lines.hpp"

namespace tcal {
namespace {

using test::framed;
using test::hhmmss;
using test::midnight;
using test::ns;


std::string pashr(double tod, const std::string& status = "1") {
  return framed("PASHR," + hhmmss(tod) + ",10.00,T,+0.50,-0.25,+0.00,0.010,0.010,0.050,2," +
                status);
}

// A receiver at 10 Hz whose ZDA date lags one second after midnight says the
// old date ten times in a row: that is not a change of the log's date. On the
// reviewed code the third lagging ZDA "changes" the date back one day, and
// the lines of the next second are dated 2026-12-31 00:00:0x.
TEST(NmeaReview, DateLagAtTenHzKeepsTheDate) {
  nmea::UtcDater d(nmea::Zda{86399.0, 2026, 12, 31});
  for (int k = 0; k <= 30; ++k) {
    const double t = 86399.0 + 0.1 * k;  // seconds since 2026-12-31 00:00
    const double tod = std::fmod(t, 86400.0);
    const bool lag = t < 86401.0;
    const nmea::Zda z = lag && t >= 86400.0 ? nmea::Zda{tod, 2026, 12, 31}
                        : t >= 86400.0      ? nmea::Zda{tod, 2027, 1, 1}
                                            : nmea::Zda{tod, 2026, 12, 31};
    EXPECT_EQ(d.push({tod, z}), midnight(2026, 12, 31) + ns(t)) << "k = " << k;
  }
}

// One line with a wild time of day (valid checksum), just over 12 h from the
// next line: the rest of the log must keep its day. On the reviewed code every
// later line is dated one day early (the reference moved to the wild line).
TEST(NmeaReview, OneWildTimeDoesNotShiftTheRestADay) {
  nmea::UtcDater d(nmea::Zda{43200.0, 2026, 6, 15});
  for (int k = 0; k < 100; ++k) d.push({43200.0 + 0.1 * k, {}});
  d.push({9.95, {}});  // wild: 00:00:09.95
  for (int k = 100; k < 120; ++k) {
    const double tod = 43200.0 + 0.1 * k;
    EXPECT_EQ(d.push({tod, {}}), midnight(2026, 6, 15) + ns(tod)) << "k = " << k;
  }
}

// A '#' comment line is not read by the main pass; the first pass must not
// take a date from a sentence quoted in a comment either. On the reviewed
// code the anchor is 2020-01-01 from the comments.
TEST(NmeaReview, TheFirstPassSkipsCommentLines) {
  std::string text = "# " + framed("GPZDA,120000.00,01,01,2020,00,00") + "\n# " +
                     framed("GPZDA,120001.00,01,01,2020,00,00") + "\n";
  for (int k = 0; k < 30; ++k) {
    const double tod = 43200.0 + 0.1 * k;
    text += pashr(tod) + "\n";
    if (k % 10 == 0) text += framed("GPZDA," + hhmmss(tod) + ",15,06,2026,00,00") + "\n";
  }
  std::istringstream in(text);
  const InsLog log = read_ins_log(in, "c.nmea");
  ASSERT_EQ(log.attitude.size(), 30u);
  EXPECT_EQ(log.attitude.front().t_utc_ns, midnight(2026, 6, 15) + ns(43200.0));
}

// gpsd-style captures head a log with comments; more than 200 of them made
// the format detection fall back to CSV ("duplicated column '0.010'").
TEST(NmeaReview, ALongCommentHeaderIsStillNmea) {
  std::string text;
  for (int k = 0; k < 201; ++k) text += "# capture note\n";
  for (int k = 0; k < 20; ++k) {
    const double tod = 43200.0 + 0.1 * k;
    text += pashr(tod) + "\n";
    if (k % 10 == 0) text += framed("GPZDA," + hhmmss(tod) + ",15,06,2026,00,00") + "\n";
  }
  std::istringstream in(text);
  EXPECT_EQ(read_ins_log(in, "h.nmea").format, InsLogFormat::nmea);
}

// A serial dropout: a sentence cut short, then a whole one on the same line.
// '$' cannot occur inside a sentence, so the whole one can be read; the
// reviewed code counts the line as one "bad character" and loses both.
TEST(NmeaReview, ASentenceAfterATruncatedOneIsRead) {
  std::string text = framed("GPZDA,120000.00,15,06,2026,00,00") + "\n";
  text += pashr(43200.0) + "\n";
  text += "$PASHR,120000.10,10.0" + pashr(43200.2) + "\n";
  text += pashr(43200.3) + "\n";
  std::istringstream in(text);
  const InsLog log = read_ins_log(in, "t.nmea");
  EXPECT_EQ(log.attitude.size(), 3u);
}

// An INS status that is present but not an integer is not "no field": with
// the default (NovAtel: 1) filter the reviewed code takes it as aligned.
TEST(NmeaReview, AGarbageInsStatusIsNotTakenAsAligned) {
  for (const char* st : {"X", "1.5", "2000000"}) {
    const nmea::ParseResult r = nmea::parse_sentence(pashr(43200.0, st));
    const bool taken = r.status == nmea::Status::ok &&
                       nmea::PashrStatusFilter{}.accepts(
                           std::get<nmea::Pashr>(*r.sentence).ins_status);
    EXPECT_FALSE(taken) << st;
  }
}

// Second 60 exists only in a leap second (23:59:60); 12:05:60 is a bad time,
// not 12:06:00.
TEST(NmeaReview, SecondSixtyOnlyAtTheEndOfTheDay) {
  const nmea::ParseResult r =
      nmea::parse_sentence(framed("GPGGA,120560.00,4352.8000,N,12521.0000,E,4,12,0.8,200.0,M,-12.5,M,,"));
  EXPECT_EQ(r.status, nmea::Status::corrupt);
}


// A stream that fails part way (an I/O error; or std::bad_alloc on a very
// long line, which std::getline turns into badbit): the reviewed reader takes
// badbit for the end of the log and returns the first part, without a word
// (measured: `ulimit -v 450000` and a 150 MB line in the middle of a log give
// rc 0 and half the sightings "outside the INS log").
class FailingBuf : public std::streambuf {
 public:
  FailingBuf(std::string text, std::size_t fail_at) : text_(std::move(text)), fail_at_(fail_at) {}

 protected:
  int_type underflow() override {
    if (pos_ >= text_.size()) return traits_type::eof();
    if (pos_ >= fail_at_) throw std::runtime_error("I/O error");
    const std::size_t n = std::min<std::size_t>(64, text_.size() - pos_);
    char* p = text_.data() + pos_;
    setg(p, p, p + n);
    pos_ += n;
    return traits_type::to_int_type(*p);
  }
  pos_type seekoff(off_type off, std::ios_base::seekdir dir, std::ios_base::openmode) override {
    if (dir != std::ios_base::beg) return pos_type(off_type(-1));
    return seekpos(pos_type(off), std::ios_base::in);
  }
  pos_type seekpos(pos_type p, std::ios_base::openmode) override {
    pos_ = static_cast<std::size_t>(p);
    setg(nullptr, nullptr, nullptr);
    return p;
  }

 private:
  std::string text_;
  std::size_t fail_at_, pos_ = 0;
};

TEST(NmeaReview, AReadErrorIsNotTheEndOfTheLog) {
  std::string text;
  for (int k = 0; k < 200; ++k) {
    const double tod = 43200.0 + 0.1 * k;
    text += pashr(tod) + "\n";
    if (k % 10 == 0) text += framed("GPZDA," + hhmmss(tod) + ",15,06,2026,00,00") + "\n";
  }
  FailingBuf whole(text, std::string::npos);  // the stream itself works
  std::istream whole_in(&whole);
  EXPECT_EQ(read_ins_log(whole_in, "f.nmea").attitude.size(), 200u);
  FailingBuf buf(text, text.size() / 2);
  std::istream in(&buf);
  EXPECT_THROW((void)read_ins_log(in, "f.nmea"), std::exception)
      << "a log cut short by a read error was taken as complete";
}

}  // namespace
}  // namespace tcal
