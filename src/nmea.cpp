#include "tcal/nmea.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "tcal/number.hpp"
#include "tcal/utc_time.hpp"
#include "text_fields.hpp"

namespace tcal::nmea {

std::uint8_t checksum(std::string_view body) {
  std::uint8_t x = 0;
  for (const char c : body) x ^= static_cast<std::uint8_t>(c);
  return x;
}

namespace {

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

std::optional<int> integer(std::string_view s) {
  const ParsedInteger p = parse_integer(s);
  if (p.status != NumberStatus::ok || p.value < -1000000 || p.value > 1000000) return std::nullopt;
  return static_cast<int>(p.value);
}

// Digits with an optional point and more digits: NMEA's fixed-point
// fields (times, latitude and longitude minutes) have no sign or exponent.
bool fixed_point(std::string_view s) {
  const std::size_t dot = s.find('.');
  const auto digits = [](std::string_view d) {
    return std::all_of(d.begin(), d.end(), [](char c) { return c >= '0' && c <= '9'; });
  };
  return !s.empty() && s.front() != '.' && digits(s.substr(0, dot)) &&
         (dot == std::string_view::npos || digits(s.substr(dot + 1)));
}

// hhmmss[.sss] → seconds of the day; second 60 only at 23:59 (a leap
// second: whether the day has one is the dater's to decide).
std::optional<double> time_of_day(std::string_view s) {
  if (s.size() < 6 || !fixed_point(s) || s.find('.') < 6) return std::nullopt;
  const int h = (s[0] - '0') * 10 + (s[1] - '0');
  const int m = (s[2] - '0') * 10 + (s[3] - '0');
  const auto sec = number_or_nullopt(s.substr(4));
  if (!sec || h > 23 || m > 59 || *sec < 0 || *sec >= 61) return std::nullopt;
  if (*sec >= 60 && !(h == 23 && m == 59)) return std::nullopt;
  return h * 3600.0 + m * 60.0 + *sec;
}

// (d)ddmm.mmmm + hemisphere → signed degrees.
std::optional<double> angle_dm(std::string_view v, std::string_view hemi, int deg_digits, char pos,
                               char neg, double limit) {
  if (v.size() < static_cast<std::size_t>(deg_digits) + 2 || hemi.size() != 1) return std::nullopt;
  if (!fixed_point(v)) return std::nullopt;
  const auto d = integer(v.substr(0, static_cast<std::size_t>(deg_digits)));
  const auto m = number_or_nullopt(v.substr(static_cast<std::size_t>(deg_digits)));
  if (!d || !m || *d < 0 || *m < 0 || *m >= 60) return std::nullopt;
  const double a = *d + *m / 60.0;
  if (a > limit) return std::nullopt;
  if (hemi[0] == pos) return a;
  if (hemi[0] == neg) return -a;
  return std::nullopt;
}

ParseResult corrupt(std::string type, std::string problem) {
  ParseResult r;
  r.status = Status::corrupt;
  r.type = std::move(type);
  r.problem = std::move(problem);
  return r;
}

ParseResult no_data(std::string type, std::string what) {
  ParseResult r = corrupt(std::move(type), std::move(what));
  r.status = Status::no_data;
  return r;
}

ParseResult unsupported(std::string type) {
  ParseResult r;
  r.status = Status::unsupported;
  r.type = std::move(type);
  return r;
}

template <class T>
ParseResult ok(std::string type, T sentence) {
  ParseResult r;
  r.status = Status::ok;
  r.type = std::move(type);
  r.sentence = std::move(sentence);
  return r;
}

// A calendar date that exists (no 31 February).
bool date_exists(int y, int m, int d) {
  return y >= 1970 && y <= 2200 && m >= 1 && m <= 12 && d >= 1 && d <= days_in_month(y, m);
}

ParseResult parse_pashr(const std::vector<std::string_view>& f) {
  // f[0] PASHR, 1 time, 2 heading, 3 T, 4 roll, 5 pitch, 6 heave,
  // 7..9 roll/pitch/heading accuracy, 10 GPS quality, 11 INS status.
  // Ashtech's own $PASHR messages name their kind first ($PASHR,POS,…,
  // $PASHR,ATT,…): other messages, not the NovAtel attitude read here.
  if (f.size() > 1 && !f[1].empty() && (f[1][0] < '0' || f[1][0] > '9'))
    return unsupported("PASHR," + std::string(f[1].substr(0, 8)));
  if (f.size() < 6) return corrupt("PASHR", "too few fields");
  if (f.size() > 12) return corrupt("PASHR", "too many fields");
  if (f[1].empty()) return no_data("PASHR", "empty time");
  if (f[2].empty() || f[4].empty() || f[5].empty()) return no_data("PASHR", "empty attitude");
  Pashr p;
  const auto t = time_of_day(f[1]);
  const auto h = number_or_nullopt(f[2]);
  const auto r = number_or_nullopt(f[4]);
  const auto pi = number_or_nullopt(f[5]);
  if (!t) return corrupt("PASHR", "bad time");
  if (!h || *h < 0 || *h > 360) return corrupt("PASHR", "bad heading");
  if (f[3] != "T") return corrupt("PASHR", "heading not true ('T' expected)");
  if (!r || std::abs(*r) > 180) return corrupt("PASHR", "bad roll");
  if (!pi || std::abs(*pi) > 90) return corrupt("PASHR", "bad pitch");
  p.time_of_day_s = *t;
  p.heading_deg = *h;
  p.roll_deg = *r;
  p.pitch_deg = *pi;
  auto opt = [&](std::size_t k) { return k < f.size() ? number_or_nullopt(f[k]) : std::nullopt; };
  p.heave_m = opt(6);
  p.roll_sigma_deg = opt(7);
  p.pitch_sigma_deg = opt(8);
  p.heading_sigma_deg = opt(9);
  if (f.size() > 10) p.gps_quality = integer(f[10]);
  // The INS status decides whether the attitude is taken: a value there
  // that is not a small integer is corrupt, not "no field".
  if (f.size() > 11 && !f[11].empty()) {
    p.ins_status = integer(f[11]);
    if (!p.ins_status || *p.ins_status < 0 || *p.ins_status > 99)
      return corrupt("PASHR", "bad INS status");
  }
  return ok("PASHR", p);
}

ParseResult parse_gga(const std::vector<std::string_view>& f) {
  // 0 xxGGA, 1 time, 2-3 lat, 4-5 lon, 6 quality, 7 satellites, 8 HDOP,
  // 9-10 altitude M, 11-12 geoid separation M, 13 age, 14 station.
  if (f.size() < 13) return corrupt("GGA", "too few fields");
  if (f.size() > 15) return corrupt("GGA", "too many fields");
  // Null fields are "no data": a receiver without a fix writes
  // `$GPGGA,,,,,,0,…` or its time alone.
  if (f[6].empty()) return no_data("GGA", "empty fix quality");
  const auto q = integer(f[6]);
  if (!q || *q < 0 || *q > 9) return corrupt("GGA", "bad fix quality");
  if (*q == 0) return no_data("GGA", "no fix");
  if (f[1].empty()) return no_data("GGA", "empty time");
  if (f[2].empty() || f[3].empty() || f[4].empty() || f[5].empty())
    return no_data("GGA", "empty position");
  Gga g;
  const auto t = time_of_day(f[1]);
  if (!t) return corrupt("GGA", "bad time");
  g.time_of_day_s = *t;
  g.quality = *q;
  const auto lat = angle_dm(f[2], f[3], 2, 'N', 'S', 90);
  const auto lon = angle_dm(f[4], f[5], 3, 'E', 'W', 180);
  if (!lat) return corrupt("GGA", "bad latitude");
  if (!lon) return corrupt("GGA", "bad longitude");
  g.lat_deg = *lat;
  g.lon_deg = *lon;
  // Altitude and separation: each may be null (POS MV's $INGGA leaves
  // them empty); the fix keeps its latitude and longitude, height unknown.
  auto metres = [&](std::size_t v, std::size_t unit, std::optional<double>& out) {
    if (f[v].empty()) return f[unit].empty() || f[unit] == "M";
    out = number_or_nullopt(f[v]);
    return out.has_value() && f[unit] == "M" && std::abs(*out) <= 1e5;
  };
  if (!metres(9, 10, g.altitude_m)) return corrupt("GGA", "bad altitude");
  if (!metres(11, 12, g.geoid_separation_m)) return corrupt("GGA", "bad geoid separation");
  return ok("GGA", g);
}

ParseResult parse_zda(const std::vector<std::string_view>& f) {
  // 0 xxZDA, 1 time, 2 day, 3 month, 4 year, 5-6 local zone.
  if (f.size() < 5 || f.size() > 7) return corrupt("ZDA", "wrong number of fields");
  if (f[1].empty() || f[2].empty() || f[3].empty() || f[4].empty())
    return no_data("ZDA", "empty time or date");
  const auto t = time_of_day(f[1]);
  const auto d = integer(f[2]);
  const auto m = integer(f[3]);
  const auto y = integer(f[4]);
  if (!t) return corrupt("ZDA", "bad time");
  if (!y || f[4].size() != 4 || !m || !d || !date_exists(*y, *m, *d))
    return corrupt("ZDA", "bad date");
  return ok("ZDA", Zda{*t, *y, *m, *d});
}

ParseResult parse_rmc(const std::vector<std::string_view>& f) {
  // 0 xxRMC, 1 time, 2 status A/V, 3-4 lat, 5-6 lon, 7 speed, 8 course,
  // 9 date ddmmyy, 10-11 magnetic variation, [12 mode (2.3+), 13 nav status (4.1+)].
  if (f.size() < 10) return corrupt("RMC", "too few fields");
  if (f.size() > 14) return corrupt("RMC", "too many fields");
  if (f[1].empty() || f[9].empty()) return no_data("RMC", "empty time or date");
  if (f[2] != "A" && f[2] != "V") return corrupt("RMC", "bad status");
  const auto t = time_of_day(f[1]);
  if (!t) return corrupt("RMC", "bad time");
  const std::string_view ds = f[9];
  if (ds.size() != 6 ||
      !std::all_of(ds.begin(), ds.end(), [](char c) { return c >= '0' && c <= '9'; }))
    return corrupt("RMC", "bad date");
  const int d = (ds[0] - '0') * 10 + (ds[1] - '0');
  const int m = (ds[2] - '0') * 10 + (ds[3] - '0');
  const int yy = (ds[4] - '0') * 10 + (ds[5] - '0');
  const int y = yy >= 80 ? 1900 + yy : 2000 + yy;
  if (!date_exists(y, m, d)) return corrupt("RMC", "bad date");
  Rmc r;
  r.date = Zda{*t, y, m, d};
  r.valid = f[2] == "A" && !(f.size() > 12 && f[12] == "N");
  return ok("RMC", r);
}

ParseResult parse_hdt(const std::vector<std::string_view>& f) {
  if (f.size() != 3) return corrupt("HDT", "wrong number of fields");
  if (f[1].empty()) return no_data("HDT", "empty heading");
  const auto h = number_or_nullopt(f[1]);
  if (!h || *h < 0 || *h > 360 || f[2] != "T") return corrupt("HDT", "bad heading");
  return ok("HDT", Hdt{*h});
}

}  // namespace

std::string_view next_sentence(std::string_view& rest, std::string_view& junk) {
  const std::size_t start = rest.find_first_of("$!");
  if (start == std::string_view::npos) {
    junk = rest;
    rest = {};
    return {};
  }
  junk = rest.substr(0, start);
  // A CR or LF ends a sentence; '$' and '!' are reserved (NMEA 0183
  // §5.1.3): one inside a line starts the next sentence, after a complete
  // or a truncated one.
  const std::size_t end = std::min(rest.find_first_of("\r\n$!", start + 1), rest.size());
  const std::string_view sentence = rest.substr(start, end - start);
  rest = rest.substr(end);
  return sentence;
}

bool junk_is_text(std::string_view junk) {
  if (junk.size() >= 3 && junk.substr(0, 3) == "\xEF\xBB\xBF") junk.remove_prefix(3);
  for (const char c : junk)
    if (static_cast<unsigned char>(c) > 0x20 && c != 0x7f) return true;
  return false;
}

ParseResult parse_sentence(std::string_view line) {
  while (!line.empty() &&
         (line.back() == '\r' || line.back() == '\n' || line.back() == ' ' || line.back() == '\t'))
    line.remove_suffix(1);
  // '!' starts an encapsulated sentence (AIS's !AIVDM): framed alike, not read.
  if (line.empty() || (line.front() != '$' && line.front() != '!'))
    return corrupt("?", "not an NMEA sentence");
  // The sentence type first, so that a truncated line is counted under it.
  const std::string_view address = line.substr(1, line.find_first_of(",*") - 1);
  // An approved sentence: a two-letter talker and the type; proprietary
  // ones start with 'P' (PASHR).
  std::string type(address);
  const bool approved = address.size() == 5 && address[0] != 'P';
  if (approved) type = std::string(address.substr(2));
  for (const char c : type)
    if (c < 'A' || c > 'Z') {
      if (c < '0' || c > '9') return corrupt("?", "not an NMEA sentence");
    }
  const std::size_t star = line.rfind('*');
  if (star == std::string_view::npos) return corrupt(type, "no checksum");
  const std::string_view body = line.substr(1, star - 1);
  for (const char c : body)
    if (c < 0x20 || c > 0x7e || c == '$' || c == '*') return corrupt(type, "bad character");
  if (line.size() > star + 3) return corrupt(type, "text after the checksum");
  if (line.size() != star + 3) return corrupt(type, "no checksum");
  const int hi = hex_value(line[star + 1]), lo = hex_value(line[star + 2]);
  if (hi < 0 || lo < 0) return corrupt(type, "no checksum");
  if (checksum(body) != hi * 16 + lo) return corrupt(type, "bad checksum");
  if (line.front() == '!') return unsupported(type);
  const auto fields = split_fields(body, ',');
  if (address == "PASHR") return parse_pashr(fields);
  if (approved && address[0] >= 'A' && address[0] <= 'Z' && address[1] >= 'A' &&
      address[1] <= 'Z') {
    if (type == "GGA") return parse_gga(fields);
    if (type == "ZDA") return parse_zda(fields);
    if (type == "RMC") return parse_rmc(fields);
    if (type == "HDT") return parse_hdt(fields);
  }
  return unsupported(type);
}

namespace {
constexpr std::int64_t kDayNs = 86400 * kNsPerS;
constexpr std::int64_t kHalfDayNs = kDayNs / 2;
constexpr std::int64_t kHourNs = 3600 * kNsPerS;
std::int64_t tod_ns(double tod_s) {
  return std::llround(tod_s * 1e9);
}
std::int64_t abs_ns(std::int64_t x) {
  return x < 0 ? -x : x;
}

// The instant with time of day `tod_s` nearest to `ref` (ties: the later).
std::int64_t nearest(std::int64_t ref, double tod_s) {
  const std::int64_t day = ref >= 0 ? ref / kDayNs : -((-ref + kDayNs - 1) / kDayNs);
  std::int64_t t = day * kDayNs + tod_ns(tod_s);
  if (t - ref > kHalfDayNs) t -= kDayNs;
  if (ref - t >= kHalfDayNs) t += kDayNs;
  return t;
}
}  // namespace

std::int64_t civil_ns(const Zda& d) {
  return days_from_civil(d.year, d.month, d.day) * kDayNs + tod_ns(d.time_of_day_s);
}

bool dates_agree(const Zda& a, const Zda& b) {
  return abs_ns(civil_ns(a) - civil_ns(b)) <= kHalfDayNs;
}

bool DateAnchorFinder::push(const Zda& d) {
  if (anchor_index_ >= 0) return true;
  seen_.push_back(d);
  const std::size_t n = seen_.size();
  if (n >= 2 && dates_agree(seen_[n - 2], seen_[n - 1])) {
    anchor_index_ = static_cast<int>(n - 2);
    return true;
  }
  if (n >= static_cast<std::size_t>(kMaxCandidates)) {
    anchor_index_ = 0;  // no two agree: the first, as without the check
    return true;
  }
  return false;
}

std::optional<Zda> DateAnchorFinder::anchor() const {
  if (seen_.empty()) return std::nullopt;
  return seen_[anchor_index_ >= 0 ? static_cast<std::size_t>(anchor_index_) : 0];
}

UtcDater::UtcDater(const Zda& anchor) : ref_ns_(civil_ns(anchor)) {}

std::int64_t UtcDater::date_time_of_day(double tod) const {
  return nearest(ref_ns_, tod);
}

std::optional<std::int64_t> UtcDater::push(const TimeOfDayStamp& s, DateVerdict* verdict) {
  DateVerdict v = DateVerdict::none;
  std::int64_t t = nearest(ref_ns_, s.time_of_day_s);
  // A line far from the reference is a jump; the line after it confirms
  // the jump (the log resumed after a gap) or not (one wild time of day).
  bool follow = abs_ns(t - ref_ns_) <= kHourNs;
  if (!follow && jump_) {
    const std::int64_t tj = nearest(*jump_, s.time_of_day_s);
    if (abs_ns(tj - *jump_) <= kHourNs) t = tj, follow = true;
  }
  if (s.date) {
    const std::int64_t td = civil_ns(*s.date);
    if (td == t) {
      v = DateVerdict::agrees;
      pending_.reset();
      pending_count_ = 0;
    } else if (pending_ && dates_agree(*pending_, *s.date) &&
               pending_count_ + 1 >= kConfirmations &&
               civil_ns(*s.date) - pending_since_ >= kConfirmationSpanNs) {
      // kConfirmations date lines in a row say the same other date: the
      // log's date really changed (a receiver that is a second late with
      // its date after midnight says it once or twice, not three times).
      v = DateVerdict::changed;
      t = td;
      pending_.reset();
      pending_count_ = 0;
    } else {
      v = DateVerdict::rejected;
      rejected_days_ = (td - t) / kDayNs;
      const bool same = pending_ && dates_agree(*pending_, *s.date);
      pending_count_ = same ? pending_count_ + 1 : 1;
      if (!same) pending_since_ = civil_ns(*s.date);
      pending_ = *s.date;
    }
  }
  // The next line is dated nearest to this one (a time of day that falls
  // by more than 12 h has passed midnight) when this one follows the
  // reference or confirms a jump; an unconfirmed jump is remembered only.
  if (follow || v == DateVerdict::agrees || v == DateVerdict::changed) {
    ref_ns_ = t;
    jump_.reset();
  } else {
    jump_ = t;
  }
  if (verdict) *verdict = v;
  // The day and time of day so found, on tcal's time scale (utc_time.hpp:
  // 23:59:60.x of a day that ends with a leap second is its own instant).
  // The day's midnight and length are looked up once a day, not per line.
  const std::int64_t tod = tod_ns(s.time_of_day_s);
  const std::int64_t day = (t - tod) / kDayNs;
  if (day != day_) {
    int y = 0, m = 0, d = 0;
    civil_from_days(day, y, m, d);
    day_ = day;
    midnight_ = utc_ns_from_civil(y, m, d, 0);
    day_length_ns_ = midnight_ ? utc_day_length_s(y, m, d) * kNsPerS : 0;
  }
  if (!midnight_ || tod < 0 || tod >= day_length_ns_) return std::nullopt;
  return *midnight_ + tod;
}

std::optional<std::vector<std::optional<std::int64_t>>> assign_utc(
    const std::vector<TimeOfDayStamp>& stamps) {
  DateAnchorFinder finder;
  for (const auto& s : stamps)
    if (s.date && finder.push(*s.date)) break;
  const auto anchor = finder.anchor();
  if (!anchor) return std::nullopt;
  UtcDater dater(*anchor);
  std::vector<std::optional<std::int64_t>> out;
  out.reserve(stamps.size());
  for (const auto& s : stamps) out.push_back(dater.push(s));
  return out;
}

PashrStatusFilter PashrStatusFilter::parse(std::string_view spec) {
  PashrStatusFilter f;
  if (spec == "any") {
    f.any = true;
    f.accepted.clear();
    return f;
  }
  if (spec == "novatel") return f;
  if (spec == "trimble") {
    f.accepted = {1, 2, 3, 4};
    return f;
  }
  f.accepted.clear();
  std::size_t start = 0;
  while (start <= spec.size()) {
    const std::size_t comma = std::min(spec.find(',', start), spec.size());
    const ParsedInteger v = parse_integer(spec.substr(start, comma - start));
    if (v.status != NumberStatus::ok || v.value < 0 || v.value > 99)
      throw std::invalid_argument("'" + std::string(spec) +
                                  "': expected any, novatel, trimble or a comma list of status "
                                  "values 0-99 (e.g. 1,2)");
    f.accepted.push_back(static_cast<int>(v.value));
    start = comma + 1;
  }
  return f;
}

bool PashrStatusFilter::accepts(std::optional<int> status) const {
  if (any || !status) return true;
  return std::find(accepted.begin(), accepted.end(), *status) != accepted.end();
}

}  // namespace tcal::nmea
