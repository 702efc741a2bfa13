#include "tcal/turntable_log.hpp"

#include <fmt/format.h>

#include <cmath>
#include <fstream>
#include <limits>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/rotation.hpp"
#include "tcal/utc_time.hpp"

namespace tcal {

AzElDeg correct_for_tracker(const AzElDeg& encoder, double tracker_x_deg, double tracker_y_deg) {
  const Eigen::Matrix3d T_t_L =
      euler_to_matrix({-deg_to_rad(encoder.az_deg), deg_to_rad(encoder.el_deg), 0.0});
  const Eigen::Vector3d u_L = direction_from_azel({tracker_x_deg, tracker_y_deg});
  return azel_from_direction(T_t_L.transpose() * u_L, wrap_0_360_deg(encoder.az_deg));
}

std::map<std::string, TargetEntry> read_target_table(std::istream& in, const std::string& source) {
  CsvReader r(in, source);
  const auto name = r.find("target");
  if (!name) r.fail_header(CsvReader::kNoColumn, "missing column 'target'");
  const auto az = r.find("target_az_deg"), el = r.find("target_el_deg");
  const auto la = r.find("target_lat_deg"), lo = r.find("target_lon_deg"), h = r.find("target_h_m");
  if (az.has_value() != el.has_value())
    r.fail_header(CsvReader::kNoColumn, "give both 'target_az_deg' and 'target_el_deg'");
  const int npos = la.has_value() + lo.has_value() + h.has_value();
  if (npos != 0 && npos != 3)
    r.fail_header(CsvReader::kNoColumn,
                  "give all of 'target_lat_deg', 'target_lon_deg', 'target_h_m' or none");
  if (!az && npos == 0)
    r.fail_header(CsvReader::kNoColumn,
                  "no target columns: give 'target_az_deg', 'target_el_deg' or "
                  "'target_lat_deg', 'target_lon_deg', 'target_h_m'");
  std::map<std::string, TargetEntry> out;
  CsvRow row;
  while (r.next(row)) {
    const std::string key = row.fields[*name];
    if (key.empty()) r.fail(row, *name, "empty target name");
    TargetEntry e;
    if (az && !row.fields[*az].empty()) {
      const double a = r.number(row, *az), b = r.number(row, *el);
      if (b < -90 || b > 90) r.fail(row, *el, "column 'target_el_deg': outside [-90, 90]");
      e.azel = AzElDeg{a, b};
    }
    if (npos == 3 && !row.fields[*la].empty()) {
      const double a = r.number(row, *la);
      if (a < -90 || a > 90) r.fail(row, *la, "column 'target_lat_deg': outside [-90, 90]");
      e.position = GeodeticPosition{a, r.number(row, *lo), r.number(row, *h)};
    }
    if (!e.azel && !e.position)
      r.fail(row, *name, "target '" + key + "' has no angles or position");
    if (!out.emplace(key, e).second) r.fail(row, *name, "target '" + key + "' given twice");
  }
  if (out.empty()) throw InputError(source, 0, 0, "no data rows after the header");
  return out;
}

std::map<std::string, TargetEntry> read_target_table(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, 0, "cannot open file");
  return read_target_table(in, path);
}

TurntableLogReader::TurntableLogReader(std::istream& in, std::string source)
    : csv_(in, std::move(source)) {
  time_ = csv_.find("time_utc");
  az_ = csv_.find("encoder_az_deg");
  el_ = csv_.find("encoder_el_deg");
  tx_ = csv_.find("tracker_x_deg");
  ty_ = csv_.find("tracker_y_deg");
  locked_ = csv_.find("locked");
  target_ = csv_.find("target");
  for (const auto& [col, name] : {std::pair{time_, "time_utc"}, std::pair{az_, "encoder_az_deg"},
                                  std::pair{el_, "encoder_el_deg"}})
    if (!col) csv_.fail_header(CsvReader::kNoColumn, std::string("missing column '") + name + "'");
  if (tx_.has_value() != ty_.has_value())
    csv_.fail_header(CsvReader::kNoColumn, "give both 'tracker_x_deg' and 'tracker_y_deg' or none");
}

std::size_t TurntableLogReader::corrupt_total() const {
  std::size_t n = 0;
  for (const auto& [k, v] : corrupt_) n += v;
  return n;
}

namespace {
// "LINE:COLUMN" of a cell, for the first corrupt row's place.
std::string cell(const CsvRow& row, std::size_t col) {
  return std::to_string(row.line) + ":" + std::to_string(row.columns[col]);
}
}  // namespace

void TurntableLogReader::count(const std::string& kind, const std::string& where) {
  if (first_problem_.empty()) first_problem_ = where + ": " + kind;
  ++corrupt_[kind];
}

bool TurntableLogReader::next(CsvRow& row, TurntableSample& s) {
  // The time screen of docs/logs.md "Time order" over the good rows. The
  // rows pass through spare_: the caller's row buffers come back to it, so
  // reading a row allocates nothing (as before the screen).
  Pending& p = spare_;
  while (true) {
    while (!screen_.ready() && next_parsed(p.row, p.sample))
      screen_.push(p.sample.t_utc_ns, std::move(p));
    if (screen_.empty()) return false;
    std::int64_t t = 0;
    const TimeVerdict v = screen_.pop(t, p);
    if (v == TimeVerdict::outlier || (v == TimeVerdict::keep && out_of_place(t))) {
      if (v == TimeVerdict::keep) screen_.retract();
      count("time stamp far from its neighbours", cell(p.row, *time_));
      continue;
    }
    if (v == TimeVerdict::backwards)
      throw InputError(
          csv_.source(), p.row.line, p.row.columns[*time_],
          fmt::format("the turntable log is not in time order: time_utc {} is {:.3f} s before "
                      "line {}'s {} and the rows after it continue from there (rows go back in "
                      "time from line {} on); sort it by time_utc (rows up to {:g} s out of "
                      "order are taken)",
                      format_iso8601_utc(t, 3), ns_to_s(latest_ - t), latest_line_,
                      format_iso8601_utc(latest_, 3),
                      first_back_line_ ? first_back_line_ : p.row.line, kOrderToleranceS));
    if (latest_line_ != 0 && t < prev_ && first_back_line_ == 0) first_back_line_ = p.row.line;
    if (latest_line_ == 0 || t > latest_) {
      latest_ = t;
      latest_line_ = p.row.line;
    }
    prev2_ = prev_;
    prev_ = t;
    ++kept_;
    std::swap(row, p.row);
    std::swap(s, p.sample);
    return true;
  }
}

// A row within the tolerance but out of place among rows that are in
// order (docs/logs.md "Time order"): the two rows kept before it and the
// look-ahead after it ascend, and it does not fit among them. Ahead: more
// than half of the look-ahead lies between the latest row kept and it (a
// row stamped 1.5 s late among 50 Hz rows, the log going on behind it).
// Behind: it is before both rows kept before it while the look-ahead goes
// on from them (a row 1.5 s early). The first row is judged by the rows
// after it alone, the last one not at all. A pair swapped fits (behind only one
// row, or ahead of only one), and a chunk reordered or reversed has rows
// around it out of order: taken as they are.
bool TurntableLogReader::out_of_place(std::int64_t t) const {
  if (kept_ == 1 || (kept_ >= 2 && prev2_ > prev_)) return false;
  const auto& next = screen_.waiting();
  const std::size_t n = std::min(next.size(), TimeStampScreen<Pending>::kLookahead);
  std::int64_t before = kept_ ? prev_ : std::numeric_limits<std::int64_t>::min();
  std::size_t between = 0;
  for (std::size_t k = 0; k < n; ++k) {
    const std::int64_t ta = next[k].first;
    if (ta < before) return false;
    before = ta;
    between += (kept_ == 0 || ta > latest_) && ta < t;
  }
  // The first row: ahead of the rows after it (nothing before it).
  if (kept_ == 0 || t > latest_) return 2 * between > n;
  // Behind the two rows before it (not the last row: nothing after it
  // says the rows are in order there).
  return n > 0 && t < prev2_;
}

bool TurntableLogReader::next_parsed(CsvRow& row, TurntableSample& s) {
  while (true) {
    try {
      if (!csv_.next(row)) return false;
    } catch (const InputError& e) {
      ++rows_;
      if (first_problem_.empty()) first_problem_ = e.what();
      ++corrupt_["malformed row"];
      continue;
    }
    ++rows_;
    bool out_of_range = false;
    const auto t = parse_iso8601_utc(row.fields[*time_], &out_of_range);
    if (!t) {
      count(out_of_range ? "time_utc " + years_outside_text() : "bad time_utc",
            cell(row, *time_));
      continue;
    }
    s.t_utc_ns = *t;
    std::optional<double> az, el;
    try {
      az = csv_.number(row, *az_);
      el = csv_.number(row, *el_);
    } catch (const InputError&) {
    }
    if (!az || *az < -360 || *az > 720 || !el || std::abs(*el) > 90) {
      const std::size_t bad = !az || *az < -360 || *az > 720 ? *az_ : *el_;
      count("bad encoder reading", cell(row, bad));
      continue;
    }
    s.encoder = AzElDeg{*az, *el};
    s.tracker_x_deg.reset();
    s.tracker_y_deg.reset();
    if (tx_) {
      try {
        s.tracker_x_deg = csv_.optional_number(row, *tx_);
        s.tracker_y_deg = csv_.optional_number(row, *ty_);
      } catch (const InputError&) {
        count("bad tracker offset", cell(row, *tx_));
        continue;
      }
      if (s.tracker_x_deg.has_value() != s.tracker_y_deg.has_value() ||
          (s.tracker_x_deg &&
           (std::abs(*s.tracker_x_deg) > 45 || std::abs(*s.tracker_y_deg) > 45))) {
        count("bad tracker offset", cell(row, *tx_));
        continue;
      }
    }
    s.locked = true;
    if (locked_) {
      const std::string& v = row.fields[*locked_];
      if (v == "1" || v == "true")
        s.locked = true;
      else if (v == "0" || v == "false")
        s.locked = false;
      else {
        count("bad locked flag", cell(row, *locked_));
        continue;
      }
    }
    if (target_) s.target = row.fields[*target_];
    return true;
  }
}

}  // namespace tcal
