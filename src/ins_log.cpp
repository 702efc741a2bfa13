#include "tcal/ins_log.hpp"

#include <fmt/format.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <fstream>
#include <istream>
#include <mutex>
#include <thread>

#include "tcal/angle.hpp"
#include "tcal/csv.hpp"
#include "tcal/error.hpp"
#include "tcal/nmea.hpp"
#include "tcal/novatel.hpp"
#include "tcal/utc_time.hpp"

namespace tcal {

const char* to_string(InsLogFormat f) {
  switch (f) {
    case InsLogFormat::nmea:
      return "NMEA 0183";
    case InsLogFormat::novatel:
      return "NovAtel OEM ASCII";
    case InsLogFormat::csv:
      return "CSV";
  }
  return "?";
}

std::size_t InsLog::corrupt_total() const {
  std::size_t n = 0;
  for (const auto& [k, v] : corrupt) n += v;
  return n;
}

namespace {

void strip(std::string& line) {
  while (!line.empty() && (line.back() == '\r' || line.back() == ' ' || line.back() == '\t'))
    line.pop_back();
}

bool is_novatel_line(const std::string& l) {
  if (l.size() < 3 || (l[0] != '#' && l[0] != '%')) return false;
  std::size_t i = 1;
  while (i < l.size() && ((l[i] >= 'A' && l[i] <= 'Z') || (l[i] >= '0' && l[i] <= '9'))) ++i;
  return i > 2 && i < l.size() && l[i] == ',';
}

// By the plurality of the first lines, not by one line: a stray NovAtel
// line must not make an NMEA log NovAtel (or the reverse); ties go to
// NovAtel, then NMEA.
InsLogFormat detect(std::istream& in) {
  std::string line;
  int seen = 0, novatel = 0, nmea = 0;
  for (int lines = 0; seen < 200 && lines < 100000 && std::getline(in, line); ++lines) {
    strip(line);
    if (line.empty()) continue;
    const bool novatel_line = is_novatel_line(line);
    if (!novatel_line && line[0] == '#') continue;  // a logger's comment: evidence of neither
    ++seen;
    if (novatel_line) {
      ++novatel;
    } else {
      // A sentence start, also after a byte-order mark or line noise.
      const std::size_t at = line.find_first_of("$!");
      if (at != std::string::npos && at + 1 < line.size() && line[at + 1] >= 'A' &&
          line[at + 1] <= 'Z')
        ++nmea;
    }
  }
  const int other = seen - novatel - nmea;
  if (novatel > 0 && novatel >= nmea && novatel >= other) return InsLogFormat::novatel;
  if (nmea > 0 && nmea >= other) return InsLogFormat::nmea;
  return InsLogFormat::csv;
}

template <class S>
void sort_unique(std::vector<S>& v, InsLog& log, const char* what) {
  std::stable_sort(v.begin(), v.end(),
                   [](const S& a, const S& b) { return a.t_utc_ns < b.t_utc_ns; });
  const auto end = std::unique(v.begin(), v.end(),
                               [](const S& a, const S& b) { return a.t_utc_ns == b.t_utc_ns; });
  if (const auto dup = static_cast<std::size_t>(v.end() - end); dup > 0)
    log.ignored[std::string(what) + ": repeated time stamp"] += dup;
  v.erase(end, v.end());
}

/// What a first pass over an NMEA log finds: whether it has position fixes
/// (the output columns are chosen before the rows are read) and its date
/// source and first trustworthy date (so that no line waits for a date).
/// It reads until it has both, the whole log at worst, and parses only the
/// GGA, ZDA and RMC lines.
struct NmeaPrescan {
  bool has_positions = false;
  bool zda = false;  ///< the date source: ZDA when the log has one, else RMC
  std::optional<nmea::Zda> anchor;
};

std::string days_text(std::int64_t days) {
  std::string t = std::to_string(days < 0 ? -days : days) + (days == 1 || days == -1 ? " day" : " days");
  t += days < 0 ? " earlier" : " later";
  if (days % 7168 == 0) t += ", a GPS week-number rollover?";  // 1024 weeks
  return t;
}

std::string fmt_status_skip(int status) {
  return "PASHR: INS status " + std::to_string(status) +
         " not accepted as aligned (--pashr-status; NovAtel: 0 = not aligned)";
}

std::string fmt_date_mismatch(const char* kind, std::int64_t days) {
  return std::string(kind) + ": date disagrees with the log's " +
         (std::string_view(kind) == "ZDA" ? "RMC" : "ZDA") + " dates (" + days_text(days) +
         "): not used";
}

std::string fmt_date_rejected(const char* kind, std::int64_t days) {
  return std::string(kind) + ": date far from the log's running date (" + days_text(days) +
         "): not used";
}

bool has_type(std::string_view l, const char* type) {
  return l.size() > 7 && l[6] == ',' && l.compare(3, 3, type) == 0;
}

NmeaPrescan prescan_nmea(std::istream& in) {
  NmeaPrescan p;
  nmea::DateAnchorFinder zda, rmc;
  bool zda_done = false, rmc_done = false;
  std::string line;
  while (!(p.has_positions && zda_done) && std::getline(in, line)) {
    if (!line.empty() && line[0] == '#') continue;  // a comment, as the main pass
    std::string_view rest(line), junk;
    for (std::string_view l = nmea::next_sentence(rest, junk); !l.empty();
         l = nmea::next_sentence(rest, junk)) {
      const bool gga = !p.has_positions && has_type(l, "GGA");
      const bool z = !zda_done && has_type(l, "ZDA");
      const bool r = !rmc_done && has_type(l, "RMC");
      if (!gga && !z && !r) continue;
      const nmea::ParseResult res = nmea::parse_sentence(l);
      if (res.status != nmea::Status::ok) continue;
      if (std::get_if<nmea::Gga>(&*res.sentence)) p.has_positions = true;
      if (const auto* d = std::get_if<nmea::Zda>(&*res.sentence); d && d->time_of_day_s < 86400)
        zda_done = zda.push(*d);
      if (const auto* m = std::get_if<nmea::Rmc>(&*res.sentence);
          m && m->valid && m->date.time_of_day_s < 86400)
        rmc_done = rmc.push(m->date);
    }
  }
  p.zda = zda.anchor().has_value();
  p.anchor = p.zda ? zda.anchor() : rmc.anchor();
  return p;
}

}  // namespace

struct InsLogReader::Prefetch {
  std::thread thread;
  std::mutex m;
  std::condition_variable cv;
  std::deque<std::vector<InsSample>> batches;
  bool done = false, stop = false;
  std::exception_ptr error;
  static constexpr std::size_t kBatch = 4096, kMaxBatches = 4;
};

InsLogReader::~InsLogReader() {
  if (!bg_) return;
  {
    std::lock_guard<std::mutex> lock(bg_->m);
    bg_->stop = true;
  }
  bg_->cv.notify_all();
  if (bg_->thread.joinable()) bg_->thread.join();
}

void InsLogReader::produce() {
  Prefetch& b = *bg_;
  try {
    std::vector<InsSample> batch;
    InsSample s;
    bool more = true;
    while (more) {
      batch.clear();
      while (batch.size() < Prefetch::kBatch && (more = next_here(s))) batch.push_back(s);
      std::unique_lock<std::mutex> lock(b.m);
      b.cv.wait(lock, [&] { return b.stop || b.batches.size() < Prefetch::kMaxBatches; });
      if (b.stop) return;
      if (!batch.empty()) b.batches.push_back(std::move(batch));
      batch = {};
      lock.unlock();
      b.cv.notify_all();
    }
  } catch (...) {
    std::lock_guard<std::mutex> lock(b.m);
    b.error = std::current_exception();
  }
  {
    std::lock_guard<std::mutex> lock(b.m);
    b.done = true;
  }
  b.cv.notify_all();
}

InsLogReader::InsLogReader(std::istream& in, const std::string& source, bool background,
                           const InsLogOptions& options)
    : in_(in), options_(options) {
  summary_.source = source;
  summary_.format = detect(in);
  if (in.bad()) throw InputError(source, 0, 0, "read error: the INS log could not be read");
  in.clear();
  in.seekg(0);
  if (!in) throw InputError(source, 0, 0, "cannot rewind the INS log");
  if (summary_.format == InsLogFormat::nmea) {
    const NmeaPrescan scan = prescan_nmea(in);
    if (in.bad()) throw InputError(source, 0, 0, "read error: the INS log could not be read");
    has_positions_ = scan.has_positions;
    date_from_zda_ = scan.zda;
    if (scan.anchor) dater_.emplace(*scan.anchor);
    in.clear();
    in.seekg(0);
  } else if (summary_.format == InsLogFormat::novatel) {
    has_positions_ = true;  // INSPVA carries the position in every record
  } else {
    csv_.emplace(in, source);
    const CsvReader& r = *csv_;
    time_ = r.find("time_utc");
    h_ = r.find("ins_heading_deg"), p_ = r.find("ins_pitch_deg"), ro_ = r.find("ins_roll_deg");
    la_ = r.find("vehicle_lat_deg"), lo_ = r.find("vehicle_lon_deg"), hm_ = r.find("vehicle_h_m");
    for (const auto& [col, name] :
         {std::pair{time_, "time_utc"}, std::pair{h_, "ins_heading_deg"},
          std::pair{p_, "ins_pitch_deg"}, std::pair{ro_, "ins_roll_deg"}})
      if (!col) r.fail_header(CsvReader::kNoColumn, std::string("missing column '") + name + "'");
    const int npos = la_.has_value() + lo_.has_value() + hm_.has_value();
    if (npos != 0 && npos != 3)
      r.fail_header(CsvReader::kNoColumn,
                    "give all three of 'vehicle_lat_deg', 'vehicle_lon_deg', 'vehicle_h_m' or none");
    has_positions_ = npos == 3;
  }
  if (background) {
    bg_ = std::make_unique<Prefetch>();
    bg_->thread = std::thread([this] { produce(); });
  }
}

bool InsLogReader::next(InsSample& out) {
  if (!bg_) return next_here(out);
  while (batch_pos_ == batch_.size()) {
    std::unique_lock<std::mutex> lock(bg_->m);
    bg_->cv.wait(lock, [&] { return !bg_->batches.empty() || bg_->done; });
    if (bg_->batches.empty()) {
      lock.unlock();
      if (bg_->thread.joinable()) bg_->thread.join();
      if (bg_->error) std::rethrow_exception(bg_->error);
      return false;
    }
    batch_ = std::move(bg_->batches.front());
    bg_->batches.pop_front();
    batch_pos_ = 0;
    lock.unlock();
    bg_->cv.notify_all();
  }
  out = batch_[batch_pos_++];
  return true;
}

bool InsLogReader::next_parsed(Pending& out) {
  while (ready_.empty()) {
    if (done_) return false;
    if (!read_more()) done_ = true;
  }
  out.sample = ready_.front();
  ready_.pop_front();
  // NovAtel and CSV: one sample per line, of the line just read. NMEA
  // samples are not located (a line may hold several sentences; the
  // backwards error names the time instead).
  out.line = summary_.format == InsLogFormat::nmea ? 0 : physical_line_;
  return true;
}

bool InsLogReader::next_timed(InsSample& out) {
  // The time screen of docs/logs.md "Time order", over all samples in file
  // order (attitude and position of NMEA interleave in time).
  Pending p;
  while (true) {
    while (!screen_.ready() && next_parsed(p)) screen_.push(p.sample.t_utc_ns, std::move(p));
    if (screen_.empty()) return false;
    std::int64_t t = 0;
    const std::optional<std::int64_t> latest = screen_.latest();
    switch (screen_.pop(t, p)) {
      case TimeVerdict::keep:
        if (ahead_of_its_kind(p.sample)) {
          screen_.retract();
          ++summary_.corrupt["time stamp far from its neighbours"];
          continue;
        }
        if (p.sample.attitude) last_attitude_ns_ = std::max(last_attitude_ns_.value_or(t), t);
        if (p.sample.position) last_position_ns_ = std::max(last_position_ns_.value_or(t), t);
        out = p.sample;
        return true;
      case TimeVerdict::outlier:
        ++summary_.corrupt["time stamp far from its neighbours"];
        continue;
      case TimeVerdict::backwards:
        throw InputError(
            summary_.source, p.line, 0,
            fmt::format("the INS log is not in time order: {} is {:.3f} s before the latest "
                        "time so far ({}) and the samples after it continue from there (a "
                        "reversed or spliced log?); sort it by time",
                        format_iso8601_utc(t, 3), ns_to_s(*latest - t),
                        format_iso8601_utc(*latest, 3)));
    }
  }
}

namespace {

// WGS84 geodetic → ECEF (closed form), metres.
Eigen::Vector3d ecef(double lat_deg, double lon_deg, double h_m) {
  constexpr double a = 6378137.0, f = 1.0 / 298.257223563, e2 = f * (2.0 - f);
  const double lat = deg_to_rad(lat_deg), lon = deg_to_rad(lon_deg);
  const double s = std::sin(lat), c = std::cos(lat);
  const double n = a / std::sqrt(1.0 - e2 * s * s);
  return {(n + h_m) * c * std::cos(lon), (n + h_m) * c * std::sin(lon), (n * (1.0 - e2) + h_m) * s};
}

// Whether fix `k` is off the path of fixes `r1`, `r2` (ins_log.hpp,
// kPositionSpeedBoundMps): beyond the speed bound from each of them, and
// beyond noise and bounded acceleration from the line through them. A fix
// without a height is compared on the ellipsoid (all three at h = 0).
template <class Fix>
bool off_path(const Fix& k, const Fix& r1, const Fix& r2) {
  const bool h = k.height_known && r1.height_known && r2.height_known;
  const Eigen::Vector3d &pk = h ? k.ecef : k.ecef_h0, &p1 = h ? r1.ecef : r1.ecef_h0,
                        &p2 = h ? r2.ecef : r2.ecef_h0;
  const double d1 = ns_to_s(k.t_ns - r1.t_ns), d2 = ns_to_s(k.t_ns - r2.t_ns);
  const double d12 = ns_to_s(r2.t_ns - r1.t_ns);
  const double far = 2.0 * kPositionNoiseM;
  if ((pk - p1).norm() <= kPositionSpeedBoundMps * std::abs(d1) + far ||
      (pk - p2).norm() <= kPositionSpeedBoundMps * std::abs(d2) + far)
    return false;
  // The line through r1, r2 at k's time: weights w1 + w2 = 1 (beyond 1 in
  // magnitude when extrapolated, and so is the noise of the line there).
  const double w2 = d1 / d12, w1 = 1.0 - w2;
  const Eigen::Vector3d line = w1 * p1 + w2 * p2;
  const double bound = kPositionNoiseM * (1.0 + std::abs(w1) + std::abs(w2)) +
                       0.5 * kPositionAccelBoundMps2 * std::abs(d1 * d2);
  return (pk - line).norm() > bound;
}

}  // namespace

bool InsLogReader::next_here(InsSample& out) {
  // The position screen (docs/logs.md "Positions far from their
  // neighbours") after the time screen: the samples wait in file order
  // while the first fix among them waits for kPositionLookahead fixes after
  // it (or the end of the log; at most kMaxWaiting samples, constant memory).
  constexpr std::size_t kMaxWaiting = 4096;
  while (true) {
    if (!screened_.empty() && screened_.front().judged) {
      out = std::move(screened_.front().sample);
      screened_.pop_front();
      return true;
    }
    if (!timed_done_ && (screened_.empty() ||
                         (unjudged_ <= kPositionLookahead && screened_.size() < kMaxWaiting))) {
      Screened q;
      if (next_timed(q.sample)) {
        q.judged = !q.sample.position;
        unjudged_ += !q.judged;
        if (const auto& p = q.sample.position)
          q.fix = {q.sample.t_utc_ns, ecef(p->lat_deg, p->lon_deg, p->h_m),
                   ecef(p->lat_deg, p->lon_deg, 0.0), q.sample.height_known};
        screened_.push_back(std::move(q));
        continue;
      }
      timed_done_ = true;
    }
    if (screened_.empty()) return false;
    judge_front_fix();
  }
}

// The first waiting sample is a fix not judged yet: judged against the fix
// kept before it and the fixes after it, by time first (one fix ahead of
// the fixes around it: the fix look-ahead of ahead_of_its_kind(), which the
// shared 8-sample look-ahead cannot give a 10 Hz GGA among 100 Hz $PASHR),
// then by position.
void InsLogReader::judge_front_fix() {
  Screened& q = screened_.front();
  const InsSample& s = q.sample;
  const Fix k = q.fix;
  std::array<const Fix*, kPositionLookahead> after{};  // the next fixes
  std::size_t n_after = 0;
  for (std::size_t i = 1; i < screened_.size() && n_after < kPositionLookahead; ++i)
    if (screened_[i].sample.position) after[n_after++] = &screened_[i].fix;
  --unjudged_;
  q.judged = true;
  // A fix 'ahead' is a wrong time stamp: the whole sample goes. A fix off
  // the path takes only its position (an INSPVA's attitude stays).
  auto drop = [&](bool position_only) {
    ++summary_.corrupt[position_only ? "position far from its neighbours"
                                     : "time stamp far from its neighbours"];
    if (position_only && s.attitude)
      q.sample.position.reset();
    else
      screened_.pop_front();
  };
  if (kept_fix_) {
    const std::int64_t last = kept_fix_->t_ns;
    // Not later than the fix before: passed on (InsStreamInterpolator
    // skips and counts it as out of order), never a reference.
    if (k.t_ns <= last) return;
    std::size_t behind = 0;
    for (std::size_t j = 0; j < n_after; ++j)
      behind += after[j]->t_ns > last && after[j]->t_ns <= k.t_ns;
    if (2 * behind > n_after) return drop(false);
  }
  // Position: against the pairs (fix before, each fix after); the first fix
  // against the fixes after it, the last one against the two before it.
  std::size_t pairs = 0, off = 0;
  auto judge = [&](const Fix& r1, const Fix& r2) {
    if (r1.t_ns == r2.t_ns || r1.t_ns == k.t_ns || r2.t_ns == k.t_ns) return;
    ++pairs;
    off += off_path(k, r1, r2);
  };
  if (kept_fix_) {
    for (std::size_t j = 0; j < n_after; ++j) judge(*kept_fix_, *after[j]);
    if (n_after == 0 && kept_fix_before_) judge(*kept_fix_before_, *kept_fix_);
  } else {
    for (std::size_t j = 1; j < n_after; ++j) judge(*after[0], *after[j]);
  }
  if (2 * off > pairs) return drop(true);
  kept_fix_before_ = kept_fix_;
  kept_fix_ = k;
}

// A sample the screen keeps (within the tolerance of the latest time) but
// ahead of the latest of its kind, with more than half of the look-ahead's
// samples of that kind between the two: the log goes on from the latest and
// this one alone jumped ahead (a $PASHR 0.5 s ahead). Taken, it would leave
// the samples after it behind it, skipped as out of order (a 0.5 s gap);
// so it is the outlier. A pair swapped in the log is not (one sample of the
// look-ahead behind it), nor a gap (the samples after it continue from it).
bool InsLogReader::ahead_of_its_kind(const InsSample& s) const {
  auto judge = [&](const std::optional<std::int64_t>& last, bool attitude) {
    if (!last || s.t_utc_ns <= *last) return false;
    std::size_t of_kind = 0, between = 0;
    for (const auto& [t, q] : screen_.waiting()) {
      if (attitude ? !q.sample.attitude : !q.sample.position) continue;
      ++of_kind;
      between += t > *last && t < s.t_utc_ns;
    }
    return 2 * between > of_kind;
  };
  return (s.attitude && judge(last_attitude_ns_, true)) ||
         (s.position && judge(last_position_ns_, false));
}

bool InsLogReader::read_more() {
  if (csv_) return read_csv_row();
  std::string& line = line_;
  while (std::getline(in_, line)) {
    ++physical_line_;
    strip(line);
    if (line.empty()) continue;
    ++summary_.lines;
    if (summary_.format == InsLogFormat::nmea) {
      // A NovAtel line in an NMEA log is foreign, not a corrupt sentence.
      if (is_novatel_line(line))
        ++summary_.ignored["NovAtel line in an NMEA log"];
      else
        nmea_line(line);
    } else {
      novatel_line(line);
    }
    return true;
  }
  // The end of the stream, or an error (a device error, a line too long for
  // memory): an error must not pass for the end of the log.
  if (in_.bad())
    throw InputError(summary_.source, physical_line_ + 1, 0,
                     "read error: the INS log could not be read past this line");
  return false;
}

void InsLogReader::nmea_line(const std::string& line) {
  // Loggers (gpsd's captures among them) head a log with '#' comments.
  if (line[0] == '#') return void(++summary_.ignored["comment line (#)"]);
  // The common case, one sentence a line, in one parse; a line that holds
  // more (or noise before its sentence) is split.
  if (line[0] == '$' || line[0] == '!') {
    nmea::ParseResult r = nmea::parse_sentence(line);
    if (r.status != nmea::Status::corrupt || line.find_first_of("$!\r", 1) == std::string::npos)
      return nmea_parsed(r);
  }
  std::string_view rest(line), junk;
  for (;;) {
    const std::string_view sentence = nmea::next_sentence(rest, junk);
    if (nmea::junk_is_text(junk))
      ++summary_.corrupt[sentence.empty() && junk.size() == line.size()
                             ? "?: not an NMEA sentence"
                             : "?: text outside a sentence"];
    if (sentence.empty()) return;
    nmea_parsed(nmea::parse_sentence(sentence));
  }
}

void InsLogReader::nmea_parsed(const nmea::ParseResult& r) {
  if (r.status == nmea::Status::corrupt) return void(++summary_.corrupt[r.type + ": " + r.problem]);
  if (r.status == nmea::Status::unsupported) return void(++summary_.ignored[r.type + ": not used"]);
  if (r.status == nmea::Status::no_data)
    return void(++summary_.ignored[r.type + ": no data (" + r.problem + ")"]);
  InsSample s;
  nmea::TimeOfDayStamp stamp;
  const char* date_kind = nullptr;
  if (const auto* p = std::get_if<nmea::Pashr>(&*r.sentence)) {
    if (!options_.pashr_status.accepts(p->ins_status))
      return void(++summary_.ignored[fmt_status_skip(*p->ins_status)]);
    stamp.time_of_day_s = p->time_of_day_s;
    s.attitude = Attitude{p->heading_deg, p->pitch_deg, p->roll_deg};
  } else if (const auto* g = std::get_if<nmea::Gga>(&*r.sentence)) {
    stamp.time_of_day_s = g->time_of_day_s;
    const auto h = g->ellipsoidal_height_m();
    s.position = GeodeticPosition{g->lat_deg, g->lon_deg, h.value_or(0.0)};
    s.height_known = h.has_value();
    if (!h) ++summary_.ignored["GGA: height unknown (null altitude or geoid separation; position kept)"];
  } else if (const auto* z = std::get_if<nmea::Zda>(&*r.sentence)) {
    stamp = {z->time_of_day_s, *z};
    date_kind = "ZDA";
  } else if (const auto* m = std::get_if<nmea::Rmc>(&*r.sentence)) {
    if (!m->valid) return void(++summary_.ignored["RMC: status V (no valid fix): date not used"]);
    stamp = {m->date.time_of_day_s, m->date};
    date_kind = "RMC";
  } else {
    // $..HDT: heading only, no time; the attitude comes from $PASHR.
    return void(++summary_.ignored["HDT: heading taken from $PASHR"]);
  }
  if (!dater_)
    throw InputError(summary_.source, 0, 0,
                     "the date of the NMEA times is unknown: no $..ZDA, nor $..RMC with status A, "
                     "with a valid checksum (SPEC 5.1)");
  // The date source (ZDA when the log has one, else RMC) sets the date; the
  // other kind is only checked against it.
  const bool source = date_kind && (std::string_view(date_kind) == "ZDA") == date_from_zda_;
  if (date_kind && !source) {
    const std::int64_t t = dater_->date_time_of_day(stamp.time_of_day_s);
    if (t != nmea::civil_ns(*stamp.date))
      ++summary_.ignored[fmt_date_mismatch(date_kind, (nmea::civil_ns(*stamp.date) - t) /
                                                         (86400 * kNsPerS))];
    stamp.date.reset();
  }
  nmea::UtcDater::DateVerdict verdict{};
  const std::optional<std::int64_t> t = dater_->push(stamp, &verdict);
  if (verdict == nmea::UtcDater::DateVerdict::rejected)
    ++summary_.ignored[fmt_date_rejected(date_kind, dater_->last_rejected_days())];
  else if (verdict == nmea::UtcDater::DateVerdict::changed)
    ++summary_.ignored[std::string(date_kind) + ": the log's date changed (three date lines in a row agree)"];
  if (!t)
    return void(++summary_.corrupt[r.type + (stamp.time_of_day_s >= 86400
                                                 ? ": second 60 on a day without a leap second"
                                                 : ": date " + years_outside_text())]);
  s.t_utc_ns = *t;
  if (s.attitude || s.position) ready_.push_back(s);
}

void InsLogReader::novatel_line(const std::string& line) {
  // An NMEA sentence in a NovAtel log (receivers interleave them) is
  // foreign, not a corrupt NovAtel line.
  if (line[0] == '$') return void(++summary_.ignored["NMEA sentence in a NovAtel log"]);
  const novatel::ParseResult r = novatel::parse_line(line);
  if (r.status == novatel::Status::corrupt) return void(++summary_.corrupt[r.type + ": " + r.problem]);
  if (r.status == novatel::Status::unsupported) return void(++summary_.ignored[r.type + ": not used"]);
  const novatel::Inspva& v = *r.inspva;
  if (!v.attitude_valid()) return void(++summary_.ignored[r.type + ": " + v.status]);
  // NovAtel azimuth = heading, pitch and roll as SPEC section 1 (novatel.hpp).
  ready_.push_back({v.utc_ns(), Attitude{wrap_0_360_deg(v.azimuth_deg), v.pitch_deg, v.roll_deg},
                    GeodeticPosition{v.lat_deg, v.lon_deg, v.height_m}});
}

bool InsLogReader::read_csv_row() {
  CsvReader& r = *csv_;
  CsvRow& row = row_;
  try {
    if (!r.next(row)) return false;
  } catch (const InputError&) {
    ++summary_.lines;
    ++summary_.corrupt["CSV: malformed row"];
    return true;
  }
  ++summary_.lines;
  physical_line_ = row.line;
  bool out_of_range = false;
  const auto t = parse_iso8601_utc(row.fields[*time_], &out_of_range);
  if (!t)
    return ++summary_.corrupt[out_of_range ? "CSV: time_utc " + years_outside_text()
                                           : "CSV: bad time_utc"],
           true;
  try {
    const Attitude a{r.number(row, *h_), r.number(row, *p_), r.number(row, *ro_)};
    if (std::abs(a.pitch_deg) > 90 || std::abs(a.roll_deg) > 180)
      return ++summary_.corrupt["CSV: attitude out of range"], true;
    InsSample s{*t, a, std::nullopt};
    if (has_positions_) {
      const auto plat = r.optional_number(row, *la_), plon = r.optional_number(row, *lo_),
                 ph = r.optional_number(row, *hm_);
      if (plat && plon && ph && std::abs(*plat) <= 90)
        s.position = GeodeticPosition{*plat, *plon, *ph};
      else
        ++summary_.ignored["CSV: row without a (valid) position"];
    }
    ready_.push_back(s);
  } catch (const InputError&) {
    ++summary_.corrupt["CSV: bad number"];
  }
  return true;
}

InsLog read_ins_log(std::istream& in, const std::string& source, const InsLogOptions& options) {
  InsLogReader reader(in, source, /*background=*/false, options);
  std::vector<AttitudeSample> att;
  std::vector<PositionSample> pos;
  InsSample s;
  while (reader.next(s)) {
    if (s.attitude) att.push_back({s.t_utc_ns, *s.attitude});
    if (s.position) pos.push_back({s.t_utc_ns, *s.position, s.height_known});
  }
  InsLog log = reader.summary();
  log.attitude = std::move(att);
  log.position = std::move(pos);
  sort_unique(log.attitude, log, "attitude");
  sort_unique(log.position, log, "position");
  if (log.attitude.empty()) throw no_attitude(log);
  return log;
}

InsLog read_ins_log(const std::string& path, const InsLogOptions& options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, 0, "cannot open file");
  return read_ins_log(in, path, options);
}

InputError no_attitude(const InsLog& log) {
  std::string why;
  std::size_t status = 0, no_data = 0;
  for (const auto& [k, v] : log.ignored) {
    if (k.rfind("PASHR: INS status", 0) == 0) status += v;
    if (k.rfind("PASHR: no data", 0) == 0) no_data += v;
  }
  if (no_data > 0) why += ", " + std::to_string(no_data) + " $PASHR with null fields";
  if (status > 0)
    why += "; " + std::to_string(status) +
           " $PASHR lines were skipped for their INS status field (a value --pashr-status "
           "does not accept; by default NovAtel's 1 = aligned). Makers define that field "
           "differently: if yours is aligned, give --pashr-status any (or the values that mean "
           "aligned, e.g. --pashr-status trimble or 0,1; docs/logs.md)";
  return InputError(log.source, 0, 0,
                    std::string("no usable attitude line in the INS log (") + to_string(log.format) +
                        ", " + std::to_string(log.lines) + " lines, " +
                        std::to_string(log.corrupt_total()) + " corrupt" +
                        (why.empty() || why[0] == ';' ? ")" + why : why + ")"));
}

Attitude slerp_attitude(const Attitude& a, const Attitude& b, double f) {
  const Eigen::Quaterniond qa(T_n_i_from_attitude(a)), qb(T_n_i_from_attitude(b));
  const Eigen::Matrix3d T = qa.slerp(f, qb).toRotationMatrix();
  const EulerRad e = matrix_to_euler(T);  // T = T(−H, P, R)
  return {wrap_0_360_deg(rad_to_deg(-e.alpha_rad)), rad_to_deg(e.beta_rad),
          rad_to_deg(e.gamma_rad)};
}

InsInterpolator::InsInterpolator(const InsLog& log, double max_gap_s, double max_position_gap_s,
                                 double rate_window_s)
    : log_(log),
      max_gap_ns_(std::llround(max_gap_s * 1e9)),
      max_position_gap_ns_(std::llround(max_position_gap_s * 1e9)),
      rate_half_window_ns_(std::llround(rate_window_s * 0.5e9)) {}

namespace {
// Index k with v[k].t ≤ t ≤ v[k+1].t; nullopt when t is outside.
template <class V>
std::optional<std::size_t> bracket(const V& v, std::int64_t t) {
  if (v.size() < 2 || t < v.front().t_utc_ns || t > v.back().t_utc_ns) return std::nullopt;
  auto it = std::upper_bound(v.begin(), v.end(), t,
                             [](std::int64_t x, const auto& s) { return x < s.t_utc_ns; });
  std::size_t k = static_cast<std::size_t>(it - v.begin());
  if (k == v.size()) --k;  // t equals the last time
  return k - 1;
}

struct Limits {
  std::int64_t max_gap_ns, max_position_gap_ns, rate_half_window_ns;
};

/// The position at `t` into `q` (false, with q.status set, when there is
/// none): linear between the bracketing fixes, or the one fix of a log
/// that has one, at its time.
template <class VP>
bool position_at(const VP& p, const Limits& lim, std::int64_t t, InsQuery& q) {
  if (p.size() == 1 && p.front().t_utc_ns == t) {
    q.state.position = p.front().position;
    q.state.height_known = p.front().height_known;
    return true;
  }
  const auto j = bracket(p, t);
  if (!j) {
    q.status = InsLookup::outside;
    return false;
  }
  const PositionSample &pa = p[*j], &pb = p[*j + 1];
  const std::int64_t pdt = pb.t_utc_ns - pa.t_utc_ns;
  if (pdt > lim.max_position_gap_ns) {
    q.status = InsLookup::position_gap;
    return false;
  }
  const double g = static_cast<double>(t - pa.t_utc_ns) / static_cast<double>(pdt);
  const double dlon = wrap_pm180_deg(pb.position.lon_deg - pa.position.lon_deg);
  q.state.position =
      GeodeticPosition{pa.position.lat_deg + g * (pb.position.lat_deg - pa.position.lat_deg),
                       wrap_pm180_deg(pa.position.lon_deg + g * dlon),
                       pa.position.h_m + g * (pb.position.h_m - pa.position.h_m)};
  q.state.height_known = pa.height_known && pb.height_known;
  return true;
}

/// The state at `t` from attitude samples `v` and position samples `p`
/// (vectors or deques, sorted, distinct times).
template <class VA, class VP>
InsQuery query(const VA& v, const VP& p, bool positions, const Limits& lim, std::int64_t t) {
  InsQuery q;
  if (v.size() == 1 && v.front().t_utc_ns == t) {
    // A log of one attitude epoch serves a row at that very time; with no
    // second sample its rates are unknown (left empty in the sightings).
    q.state.attitude = v.front().attitude;
    q.state.rates_known = false;
    if (positions && !position_at(p, lim, t, q)) return q;
    q.status = InsLookup::ok;
    return q;
  }
  const auto k = bracket(v, t);
  if (!k) return q;
  const AttitudeSample &a = v[*k], &b = v[*k + 1];
  const std::int64_t dt_ns = b.t_utc_ns - a.t_utc_ns;
  if (dt_ns > lim.max_gap_ns) {
    q.status = InsLookup::attitude_gap;
    return q;
  }
  const double f = static_cast<double>(t - a.t_utc_ns) / static_cast<double>(dt_ns);
  const double dt = ns_to_s(dt_ns);
  q.state.attitude = slerp_attitude(a.attitude, b.attitude, f);
  // Rates: from the bracketing samples, or widened to the samples at or
  // beyond t ∓ window/2 (heading and roll unwrapped step by step). The
  // window stops at a gap, so it never differences across one.
  std::size_t ia = *k, ib = *k + 1;
  while (ia > 0 && v[ia].t_utc_ns > t - lim.rate_half_window_ns &&
         v[ia].t_utc_ns - v[ia - 1].t_utc_ns <= lim.max_gap_ns)
    --ia;
  while (ib + 1 < v.size() && v[ib].t_utc_ns < t + lim.rate_half_window_ns &&
         v[ib + 1].t_utc_ns - v[ib].t_utc_ns <= lim.max_gap_ns)
    ++ib;
  Eigen::Vector3d change = Eigen::Vector3d::Zero();
  for (std::size_t m = ia; m < ib; ++m)
    change += Eigen::Vector3d(
        azimuth_difference_deg(v[m + 1].attitude.heading_deg, v[m].attitude.heading_deg),
        v[m + 1].attitude.pitch_deg - v[m].attitude.pitch_deg,
        wrap_pm180_deg(v[m + 1].attitude.roll_deg - v[m].attitude.roll_deg));
  q.state.rate_deg_s =
      ib - ia == 1 ? change / dt : change / ns_to_s(v[ib].t_utc_ns - v[ia].t_utc_ns);
  if (positions && !position_at(p, lim, t, q)) return q;
  q.status = InsLookup::ok;
  return q;
}

}  // namespace

InsQuery InsInterpolator::at(std::int64_t t) const {
  return query(log_.attitude, log_.position, !log_.position.empty(),
               {max_gap_ns_, max_position_gap_ns_, rate_half_window_ns_}, t);
}

InsStreamInterpolator::InsStreamInterpolator(InsLogReader& reader, double max_gap_s,
                                             double max_position_gap_s, double rate_window_s)
    : reader_(reader),
      max_gap_ns_(std::llround(max_gap_s * 1e9)),
      max_position_gap_ns_(std::llround(max_position_gap_s * 1e9)),
      rate_half_window_ns_(std::llround(rate_window_s * 0.5e9)),
      retention_ns_(std::llround(kRetentionS * 1e9) + rate_half_window_ns_ +
                    std::max(max_gap_ns_, max_position_gap_ns_)) {}

bool InsStreamInterpolator::can_query(std::int64_t t) const {
  return last_query_ == std::numeric_limits<std::int64_t>::min() ||
         t >= last_query_ - std::llround(kRetentionS * 1e9);
}

void InsStreamInterpolator::fill_to(std::int64_t t) {
  // Enough ahead of t for the bracket and the rate window's far end (one
  // sample beyond t + window/2), and for the position bracket.
  auto att_ready = [&] { return !att_.empty() && att_.back().t_utc_ns > t + rate_half_window_ns_; };
  auto pos_ready = [&] { return !reader_.has_positions() || (!pos_.empty() && pos_.back().t_utc_ns >= t); };
  InsSample s;
  while (!eof_ && !(att_ready() && pos_ready())) {
    if (!reader_.next(s)) {
      eof_ = true;
      break;
    }
    take(s, /*keep=*/true);
    peak_ = std::max(peak_, att_.size() + pos_.size());
    // Trim while filling too: a query far ahead of the window must not
    // make it hold the whole log up to there (constant memory).
    trim();
  }
}

void InsStreamInterpolator::trim() {
  // Samples older than the retention serve no query that can_query()
  // allows (one is kept before the boundary, for the brackets).
  const std::int64_t keep = last_query_ - retention_ns_;
  while (att_.size() > 2 && att_[1].t_utc_ns < keep) att_.pop_front();
  while (pos_.size() > 2 && pos_[1].t_utc_ns < keep) pos_.pop_front();
}

void InsStreamInterpolator::take(const InsSample& s, bool keep) {
  constexpr auto kNone = std::numeric_limits<std::int64_t>::min();
  if (s.attitude) {
    if (n_att_ > 0 && s.t_utc_ns <= last_att_) {
      ++skipped_["attitude: repeated or out-of-order time stamp"];
    } else {
      if (n_att_++ == 0) first_att_ = s.t_utc_ns;
      last_att_ = s.t_utc_ns;
      if (keep) att_.push_back({s.t_utc_ns, *s.attitude});
    }
  }
  if (s.position) {
    if (last_pos_ != kNone && s.t_utc_ns <= last_pos_) {
      ++skipped_["position: repeated or out-of-order time stamp"];
    } else {
      ++n_pos_;
      last_pos_ = s.t_utc_ns;
      if (keep) pos_.push_back({s.t_utc_ns, *s.position, s.height_known});
    }
  }
}

InsQuery InsStreamInterpolator::at(std::int64_t t) {
  if (!can_query(t))
    throw std::invalid_argument("InsStreamInterpolator: query further back than the retention");
  last_query_ = std::max(last_query_, t);
  fill_to(t);
  const InsQuery q = query(att_, pos_, reader_.has_positions(),
                           {max_gap_ns_, max_position_gap_ns_, rate_half_window_ns_}, t);
  trim();
  return q;
}

const InsLog& InsStreamInterpolator::finish() {
  // The rest of the log, counted as fill_to() would have kept it.
  InsSample s;
  auto merge = [&] {
    summary_ = reader_.summary();
    for (const auto& [k, v] : skipped_) summary_.ignored[k] += v;
  };
  try {
    while (!eof_ && reader_.next(s)) take(s, /*keep=*/false);
  } catch (...) {
    eof_ = true;
    merge();  // the counts up to the error, for the summary printed with it
    throw;
  }
  eof_ = true;
  merge();
  if (n_att_ == 0) throw no_attitude(summary_);
  return summary_;
}

}  // namespace tcal
