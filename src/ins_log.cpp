#include "tcal/ins_log.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <fstream>
#include <istream>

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

InsLogFormat detect(std::istream& in) {
  std::string line;
  int seen = 0;
  bool nmea = false;
  while (seen < 200 && std::getline(in, line)) {
    strip(line);
    if (line.empty()) continue;
    ++seen;
    if (is_novatel_line(line)) return InsLogFormat::novatel;
    if (line[0] == '$') nmea = true;
  }
  return nmea ? InsLogFormat::nmea : InsLogFormat::csv;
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

void read_nmea(std::istream& in, InsLog& log) {
  // Timed lines in log order: their time of day, the sample they become.
  struct Pending {
    enum Kind { attitude, position, date } kind;
    Attitude att;
    GeodeticPosition pos;
  };
  std::vector<nmea::TimeOfDayStamp> stamps;
  std::vector<Pending> pending;
  std::string line;
  std::size_t hdt = 0;
  while (std::getline(in, line)) {
    strip(line);
    if (line.empty()) continue;
    ++log.lines;
    const nmea::ParseResult r = nmea::parse_sentence(line);
    if (r.status == nmea::Status::corrupt) {
      ++log.corrupt[r.type + ": " + r.problem];
      continue;
    }
    if (r.status == nmea::Status::unsupported) {
      ++log.ignored[r.type + ": not used"];
      continue;
    }
    if (const auto* p = std::get_if<nmea::Pashr>(&*r.sentence)) {
      if (p->ins_status && *p->ins_status == 0) {
        ++log.ignored["PASHR: INS not aligned (status 0)"];
        continue;
      }
      stamps.push_back({p->time_of_day_s, std::nullopt});
      pending.push_back({Pending::attitude, {p->heading_deg, p->pitch_deg, p->roll_deg}, {}});
    } else if (const auto* g = std::get_if<nmea::Gga>(&*r.sentence)) {
      if (g->quality == 0) {
        ++log.ignored["GGA: no fix"];
        continue;
      }
      stamps.push_back({g->time_of_day_s, std::nullopt});
      pending.push_back(
          {Pending::position, {}, {g->lat_deg, g->lon_deg, g->ellipsoidal_height_m()}});
    } else if (const auto* z = std::get_if<nmea::Zda>(&*r.sentence)) {
      stamps.push_back({z->time_of_day_s, *z});
      pending.push_back({Pending::date, {}, {}});
    } else {
      ++hdt;  // heading only, no time: the attitude comes from $PASHR
    }
  }
  if (hdt > 0) log.ignored["HDT: heading taken from $PASHR"] += hdt;
  const auto utc = nmea::assign_utc(stamps);
  if (!utc) {
    if (stamps.empty()) return;  // reported as "no usable line"
    throw InputError(log.source, 0, 0,
                     "no $GPZDA sentence with a valid checksum: the date of the NMEA times is "
                     "unknown (SPEC 5.1)");
  }
  for (std::size_t k = 0; k < pending.size(); ++k) {
    if (pending[k].kind == Pending::attitude)
      log.attitude.push_back({(*utc)[k], pending[k].att});
    else if (pending[k].kind == Pending::position)
      log.position.push_back({(*utc)[k], pending[k].pos});
  }
}

void read_novatel(std::istream& in, InsLog& log) {
  std::string line;
  while (std::getline(in, line)) {
    strip(line);
    if (line.empty()) continue;
    ++log.lines;
    const novatel::ParseResult r = novatel::parse_line(line);
    if (r.status == novatel::Status::corrupt) {
      ++log.corrupt[r.type + ": " + r.problem];
      continue;
    }
    if (r.status == novatel::Status::unsupported) {
      ++log.ignored[r.type + ": not used"];
      continue;
    }
    const novatel::Inspva& v = *r.inspva;
    if (!v.attitude_valid()) {
      ++log.ignored[r.type + ": " + v.status];
      continue;
    }
    const std::int64_t t = v.utc_ns();
    // NovAtel azimuth = heading, pitch and roll as SPEC section 1
    // (novatel.hpp).
    log.attitude.push_back({t, {wrap_0_360_deg(v.azimuth_deg), v.pitch_deg, v.roll_deg}});
    log.position.push_back({t, {v.lat_deg, v.lon_deg, v.height_m}});
  }
}

void read_csv(std::istream& in, InsLog& log) {
  CsvReader r(in, log.source);
  const auto time = r.find("time_utc");
  const auto h = r.find("ins_heading_deg"), p = r.find("ins_pitch_deg"),
             ro = r.find("ins_roll_deg");
  const auto la = r.find("vehicle_lat_deg"), lo = r.find("vehicle_lon_deg"),
             hm = r.find("vehicle_h_m");
  for (const auto& [col, name] : {std::pair{time, "time_utc"}, std::pair{h, "ins_heading_deg"},
                                  std::pair{p, "ins_pitch_deg"}, std::pair{ro, "ins_roll_deg"}})
    if (!col) r.fail_header(CsvReader::kNoColumn, std::string("missing column '") + name + "'");
  const int npos = la.has_value() + lo.has_value() + hm.has_value();
  if (npos != 0 && npos != 3)
    r.fail_header(CsvReader::kNoColumn,
                  "give all three of 'vehicle_lat_deg', 'vehicle_lon_deg', 'vehicle_h_m' or none");
  CsvRow row;
  while (true) {
    try {
      if (!r.next(row)) break;
    } catch (const InputError&) {
      ++log.lines;
      ++log.corrupt["CSV: malformed row"];
      continue;
    }
    ++log.lines;
    const auto t = parse_iso8601_utc(row.fields[*time]);
    if (!t) {
      ++log.corrupt["CSV: bad time_utc"];
      continue;
    }
    try {
      const Attitude a{r.number(row, *h), r.number(row, *p), r.number(row, *ro)};
      if (std::abs(a.pitch_deg) > 90 || std::abs(a.roll_deg) > 180) {
        ++log.corrupt["CSV: attitude out of range"];
        continue;
      }
      log.attitude.push_back({*t, a});
      if (npos == 3) {
        const auto plat = r.optional_number(row, *la), plon = r.optional_number(row, *lo),
                   ph = r.optional_number(row, *hm);
        if (plat && plon && ph && std::abs(*plat) <= 90)
          log.position.push_back({*t, {*plat, *plon, *ph}});
        else
          ++log.ignored["CSV: row without a (valid) position"];
      }
    } catch (const InputError&) {
      ++log.corrupt["CSV: bad number"];
    }
  }
}

}  // namespace

InsLog read_ins_log(std::istream& in, const std::string& source) {
  InsLog log;
  log.source = source;
  log.format = detect(in);
  in.clear();
  in.seekg(0);
  if (!in) throw InputError(source, 0, 0, "cannot rewind the INS log");
  switch (log.format) {
    case InsLogFormat::nmea:
      read_nmea(in, log);
      break;
    case InsLogFormat::novatel:
      read_novatel(in, log);
      break;
    case InsLogFormat::csv:
      read_csv(in, log);
      break;
  }
  sort_unique(log.attitude, log, "attitude");
  sort_unique(log.position, log, "position");
  if (log.attitude.empty())
    throw InputError(source, 0, 0,
                     std::string("no usable attitude line in the INS log (") +
                         to_string(log.format) + ", " + std::to_string(log.lines) + " lines, " +
                         std::to_string(log.corrupt_total()) + " corrupt)");
  return log;
}

InsLog read_ins_log(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path, 0, 0, "cannot open file");
  return read_ins_log(in, path);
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
template <class S>
std::optional<std::size_t> bracket(const std::vector<S>& v, std::int64_t t) {
  if (v.size() < 2 || t < v.front().t_utc_ns || t > v.back().t_utc_ns) return std::nullopt;
  auto it = std::upper_bound(v.begin(), v.end(), t,
                             [](std::int64_t x, const S& s) { return x < s.t_utc_ns; });
  std::size_t k = static_cast<std::size_t>(it - v.begin());
  if (k == v.size()) --k;  // t equals the last time
  return k - 1;
}
}  // namespace

InsQuery InsInterpolator::at(std::int64_t t) const {
  InsQuery q;
  const auto k = bracket(log_.attitude, t);
  if (!k) return q;
  const AttitudeSample &a = log_.attitude[*k], &b = log_.attitude[*k + 1];
  const std::int64_t dt_ns = b.t_utc_ns - a.t_utc_ns;
  if (dt_ns > max_gap_ns_) {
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
  const auto& v = log_.attitude;
  while (ia > 0 && v[ia].t_utc_ns > t - rate_half_window_ns_ &&
         v[ia].t_utc_ns - v[ia - 1].t_utc_ns <= max_gap_ns_)
    --ia;
  while (ib + 1 < v.size() && v[ib].t_utc_ns < t + rate_half_window_ns_ &&
         v[ib + 1].t_utc_ns - v[ib].t_utc_ns <= max_gap_ns_)
    ++ib;
  Eigen::Vector3d change = Eigen::Vector3d::Zero();
  for (std::size_t m = ia; m < ib; ++m)
    change += Eigen::Vector3d(
        azimuth_difference_deg(v[m + 1].attitude.heading_deg, v[m].attitude.heading_deg),
        v[m + 1].attitude.pitch_deg - v[m].attitude.pitch_deg,
        wrap_pm180_deg(v[m + 1].attitude.roll_deg - v[m].attitude.roll_deg));
  q.state.rate_deg_s =
      ib - ia == 1 ? change / dt : change / ns_to_s(v[ib].t_utc_ns - v[ia].t_utc_ns);
  if (!log_.position.empty()) {
    const auto j = bracket(log_.position, t);
    if (!j) {
      q.status = InsLookup::outside;
      return q;
    }
    const PositionSample &pa = log_.position[*j], &pb = log_.position[*j + 1];
    const std::int64_t pdt = pb.t_utc_ns - pa.t_utc_ns;
    if (pdt > max_position_gap_ns_) {
      q.status = InsLookup::position_gap;
      return q;
    }
    const double g = static_cast<double>(t - pa.t_utc_ns) / static_cast<double>(pdt);
    const double dlon = wrap_pm180_deg(pb.position.lon_deg - pa.position.lon_deg);
    q.state.position =
        GeodeticPosition{pa.position.lat_deg + g * (pb.position.lat_deg - pa.position.lat_deg),
                         wrap_pm180_deg(pa.position.lon_deg + g * dlon),
                         pa.position.h_m + g * (pb.position.h_m - pa.position.h_m)};
  }
  q.status = InsLookup::ok;
  return q;
}

}  // namespace tcal
