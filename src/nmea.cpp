#include "tcal/nmea.hpp"

#include <charconv>
#include <cmath>

#include "tcal/utc_time.hpp"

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

std::vector<std::string_view> split_fields(std::string_view body) {
  std::vector<std::string_view> f;
  std::size_t start = 0;
  for (std::size_t i = 0; i <= body.size(); ++i)
    if (i == body.size() || body[i] == ',') {
      f.push_back(body.substr(start, i - start));
      start = i + 1;
    }
  return f;
}

// A finite decimal number; NMEA fields carry no exponents, but from_chars
// accepts them, which does no harm.
std::optional<double> number(std::string_view s) {
  if (s.empty()) return std::nullopt;
  if (s.front() == '+') s.remove_prefix(1);
  if (s.empty()) return std::nullopt;
  double v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size() || !std::isfinite(v)) return std::nullopt;
  return v;
}

std::optional<int> integer(std::string_view s) {
  if (s.empty()) return std::nullopt;
  int v = 0;
  const auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec != std::errc() || p != s.data() + s.size()) return std::nullopt;
  return v;
}

// hhmmss[.sss] → seconds of the day.
std::optional<double> time_of_day(std::string_view s) {
  if (s.size() < 6) return std::nullopt;
  for (int k = 0; k < 6; ++k)
    if (s[static_cast<std::size_t>(k)] < '0' || s[static_cast<std::size_t>(k)] > '9')
      return std::nullopt;
  const int h = (s[0] - '0') * 10 + (s[1] - '0');
  const int m = (s[2] - '0') * 10 + (s[3] - '0');
  const auto sec = number(s.substr(4));
  if (!sec || h > 23 || m > 59 || *sec < 0 || *sec >= 61) return std::nullopt;
  return h * 3600.0 + m * 60.0 + *sec;
}

// (d)ddmm.mmmm + hemisphere → signed degrees.
std::optional<double> angle_dm(std::string_view v, std::string_view hemi, int deg_digits, char pos,
                               char neg, double limit) {
  if (v.size() < static_cast<std::size_t>(deg_digits) + 2 || hemi.size() != 1) return std::nullopt;
  const auto d = integer(v.substr(0, static_cast<std::size_t>(deg_digits)));
  const auto m = number(v.substr(static_cast<std::size_t>(deg_digits)));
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

ParseResult parse_pashr(const std::vector<std::string_view>& f) {
  // f[0] PASHR, 1 time, 2 heading, 3 T, 4 roll, 5 pitch, 6 heave,
  // 7..9 roll/pitch/heading accuracy, 10 GPS quality, 11 INS status.
  if (f.size() < 6) return corrupt("PASHR", "too few fields");
  if (f.size() > 12) return corrupt("PASHR", "too many fields");
  Pashr p;
  const auto t = time_of_day(f[1]);
  const auto h = number(f[2]);
  const auto r = number(f[4]);
  const auto pi = number(f[5]);
  if (!t) return corrupt("PASHR", "bad time");
  if (!h || *h < 0 || *h > 360) return corrupt("PASHR", "bad heading");
  if (f[3] != "T") return corrupt("PASHR", "heading not true ('T' expected)");
  if (!r || std::abs(*r) > 180) return corrupt("PASHR", "bad roll");
  if (!pi || std::abs(*pi) > 90) return corrupt("PASHR", "bad pitch");
  p.time_of_day_s = *t;
  p.heading_deg = *h;
  p.roll_deg = *r;
  p.pitch_deg = *pi;
  auto opt = [&](std::size_t k) { return k < f.size() ? number(f[k]) : std::nullopt; };
  p.heave_m = opt(6);
  p.roll_sigma_deg = opt(7);
  p.pitch_sigma_deg = opt(8);
  p.heading_sigma_deg = opt(9);
  if (f.size() > 10) p.gps_quality = integer(f[10]);
  if (f.size() > 11) p.ins_status = integer(f[11]);
  ParseResult res;
  res.status = Status::ok;
  res.type = "PASHR";
  res.sentence = p;
  return res;
}

ParseResult parse_gga(const std::vector<std::string_view>& f) {
  // 0 xxGGA, 1 time, 2-3 lat, 4-5 lon, 6 quality, 7 satellites, 8 HDOP,
  // 9-10 altitude M, 11-12 geoid separation M, 13 age, 14 station.
  if (f.size() < 13) return corrupt("GGA", "too few fields");
  if (f.size() > 15) return corrupt("GGA", "too many fields");
  Gga g;
  const auto t = time_of_day(f[1]);
  const auto q = integer(f[6]);
  if (!t) return corrupt("GGA", "bad time");
  if (!q || *q < 0 || *q > 9) return corrupt("GGA", "bad fix quality");
  g.time_of_day_s = *t;
  g.quality = *q;
  ParseResult res;
  res.type = "GGA";
  if (*q == 0) {  // no fix: the other fields are usually empty
    res.status = Status::ok;
    res.sentence = g;
    return res;
  }
  const auto lat = angle_dm(f[2], f[3], 2, 'N', 'S', 90);
  const auto lon = angle_dm(f[4], f[5], 3, 'E', 'W', 180);
  const auto alt = number(f[9]);
  const auto sep = number(f[11]);
  if (!lat) return corrupt("GGA", "bad latitude");
  if (!lon) return corrupt("GGA", "bad longitude");
  if (!alt || f[10] != "M") return corrupt("GGA", "bad altitude");
  if (!sep || f[12] != "M") return corrupt("GGA", "bad geoid separation");
  g.lat_deg = *lat;
  g.lon_deg = *lon;
  g.altitude_m = *alt;
  g.geoid_separation_m = *sep;
  res.status = Status::ok;
  res.sentence = g;
  return res;
}

ParseResult parse_zda(const std::vector<std::string_view>& f) {
  // 0 xxZDA, 1 time, 2 day, 3 month, 4 year, 5-6 local zone.
  if (f.size() < 5 || f.size() > 7) return corrupt("ZDA", "wrong number of fields");
  const auto t = time_of_day(f[1]);
  const auto d = integer(f[2]);
  const auto m = integer(f[3]);
  const auto y = integer(f[4]);
  if (!t) return corrupt("ZDA", "bad time");
  if (!y || f[4].size() != 4 || !m || *m < 1 || *m > 12 || !d || *d < 1 || *d > 31)
    return corrupt("ZDA", "bad date");
  // Reject 31 February & co: the day must exist.
  if (days_from_civil(*y, *m, *d) != days_from_civil(*y, *m, 1) + (*d - 1) ||
      (*m < 12 ? days_from_civil(*y, *m + 1, 1) : days_from_civil(*y + 1, 1, 1)) <=
          days_from_civil(*y, *m, *d))
    return corrupt("ZDA", "bad date");
  ParseResult res;
  res.status = Status::ok;
  res.type = "ZDA";
  res.sentence = Zda{*t, *y, *m, *d};
  return res;
}

ParseResult parse_hdt(const std::vector<std::string_view>& f) {
  if (f.size() != 3) return corrupt("HDT", "wrong number of fields");
  const auto h = number(f[1]);
  if (!h || *h < 0 || *h > 360 || f[2] != "T") return corrupt("HDT", "bad heading");
  ParseResult res;
  res.status = Status::ok;
  res.type = "HDT";
  res.sentence = Hdt{*h};
  return res;
}

}  // namespace

ParseResult parse_sentence(std::string_view line) {
  while (!line.empty() &&
         (line.back() == '\r' || line.back() == '\n' || line.back() == ' ' || line.back() == '\t'))
    line.remove_suffix(1);
  if (line.empty() || line.front() != '$') return corrupt("?", "not an NMEA sentence");
  // The sentence type first, so that a truncated line is counted under it.
  const std::string_view address = line.substr(1, line.find_first_of(",*") - 1);
  std::string type(address);
  if (address.size() == 5 && address != "PASHR") type = std::string(address.substr(2));
  for (const char c : type)
    if (c < 'A' || c > 'Z') {
      if (c < '0' || c > '9') return corrupt("?", "not an NMEA sentence");
    }
  const std::size_t star = line.rfind('*');
  if (star == std::string_view::npos) return corrupt(type, "no checksum");
  const std::string_view body = line.substr(1, star - 1);
  for (const char c : body)
    if (c < 0x20 || c > 0x7e || c == '$' || c == '*') return corrupt(type, "bad character");
  if (line.size() != star + 3) return corrupt(type, "no checksum");
  const int hi = hex_value(line[star + 1]), lo = hex_value(line[star + 2]);
  if (hi < 0 || lo < 0) return corrupt(type, "no checksum");
  if (checksum(body) != hi * 16 + lo) return corrupt(type, "bad checksum");
  const auto fields = split_fields(body);
  if (address == "PASHR") return parse_pashr(fields);
  if (address == "GPGGA" || address == "GNGGA") return parse_gga(fields);
  if (address == "GPZDA" || address == "GNZDA") return parse_zda(fields);
  if (address == "GPHDT" || address == "GNHDT" || address == "HEHDT") return parse_hdt(fields);
  ParseResult r;
  r.status = Status::unsupported;
  r.type = type;
  return r;
}

namespace {
std::int64_t midnight_ns(const Zda& z) { return days_from_civil(z.year, z.month, z.day) * 86400 * kNsPerS; }
std::int64_t tod_ns(double tod_s) { return std::llround(tod_s * 1e9); }
constexpr std::int64_t kDayNs = 86400 * kNsPerS;
}  // namespace

void UtcDater::push(const TimeOfDayStamp& s, std::vector<std::int64_t>& dated) {
  const double tod = s.time_of_day_s;
  if (!dated_) {
    if (!s.zda) {
      waiting_.push_back(tod);
      return;
    }
    // Lines before the first ZDA take its date, the day before when their
    // time of day is later than the ZDA's.
    const Zda& z0 = *s.zda;
    for (const double w : waiting_)
      dated.push_back(midnight_ns(z0) + tod_ns(w) - (w > z0.time_of_day_s ? kDayNs : 0));
    waiting_.clear();
    dated_ = true;
    day_start_ = midnight_ns(z0);
    prev_tod_ = z0.time_of_day_s;
  }
  if (s.zda)
    day_start_ = midnight_ns(*s.zda);
  else if (tod < prev_tod_ - 12 * 3600.0)
    day_start_ += kDayNs;  // midnight passed
  dated.push_back(day_start_ + tod_ns(tod));
  prev_tod_ = tod;
}

std::optional<std::vector<std::int64_t>> assign_utc(const std::vector<TimeOfDayStamp>& stamps) {
  UtcDater dater;
  std::vector<std::int64_t> out;
  out.reserve(stamps.size());
  for (const auto& s : stamps) dater.push(s, out);
  if (!dater.has_date()) return std::nullopt;
  return out;
}

}  // namespace tcal::nmea
