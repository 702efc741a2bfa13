#include "tcal/novatel.hpp"

#include <zlib.h>

#include <charconv>
#include <cmath>
#include <vector>

#include "tcal/number.hpp"
#include "tcal/utc_time.hpp"
#include "text_fields.hpp"

namespace tcal::novatel {

namespace {

ParseResult corrupt(std::string type, std::string problem) {
  ParseResult r;
  r.type = std::move(type);
  r.problem = std::move(problem);
  return r;
}

}  // namespace

std::uint32_t crc32(std::string_view data) {
  // NovAtel's CRC is the reflected CRC-32 (polynomial 0xEDB88320) from 0
  // without the final inversion; zlib's crc32 inverts on entry and exit:
  // entering with ~0 starts its register at 0, and ~ undoes the exit's.
  return ~static_cast<std::uint32_t>(
      ::crc32_z(0xFFFFFFFFul, reinterpret_cast<const Bytef*>(data.data()), data.size()));
}

std::int64_t Inspva::utc_ns() const {
  return gps_to_unix_utc_ns(week, seconds_of_week);
}

bool Inspva::attitude_valid() const {
  return status == "INS_SOLUTION_GOOD" || status == "INS_ALIGNMENT_COMPLETE" ||
         status == "INS_HIGH_VARIANCE" || status == "INS_SOLUTION_FREE";
}

ParseResult parse_line(std::string_view line) {
  while (!line.empty() &&
         (line.back() == '\r' || line.back() == '\n' || line.back() == ' ' || line.back() == '\t'))
    line.remove_suffix(1);
  if (line.empty() || (line.front() != '#' && line.front() != '%'))
    return corrupt("?", "not a NovAtel ASCII log");
  // The log name first, so that a truncated line is counted under it.
  std::size_t end = 1;
  bool name_ok = true;
  for (; end < line.size() && line[end] != ',' && line[end] != ';' && line[end] != '*'; ++end)
    name_ok &= (line[end] >= 'A' && line[end] <= 'Z') || (line[end] >= '0' && line[end] <= '9');
  const std::string type = name_ok && end > 1 ? std::string(line.data() + 1, end - 1) : "?";
  const std::size_t star = line.rfind('*');
  if (star == std::string_view::npos) return corrupt(type, "no CRC");
  const std::string_view covered = line.substr(1, star - 1);
  for (const char c : covered)
    if (c < 0x20 || c > 0x7e) return corrupt(type, "bad character");
  const std::string_view crc_text = line.substr(star + 1);
  std::uint32_t crc = 0;
  if (crc_text.size() != 8) return corrupt(type, "no CRC");
  const auto [p, ec] = std::from_chars(crc_text.data(), crc_text.data() + 8, crc, 16);
  if (ec != std::errc() || p != crc_text.data() + 8) return corrupt(type, "no CRC");
  if (crc32(covered) != crc) return corrupt(type, "bad CRC");
  const bool long_header = line.front() == '#';
  if (!((long_header && type == "INSPVAA") || (!long_header && type == "INSPVASA"))) {
    ParseResult r;
    r.status = Status::unsupported;
    r.type = type;
    return r;
  }
  const std::size_t semi = covered.find(';');
  if (semi == std::string_view::npos) return corrupt(type, "no ';' after the header");
  const auto header = split_fields(covered.substr(0, semi), ',');
  // Long header: name, port, sequence, idle, time status, week, seconds,
  // receiver status, reserved, software version (10 fields); short: name,
  // week, seconds (3).
  if (header.size() != (long_header ? 10u : 3u)) return corrupt(type, "bad header");
  const auto f = split_fields(covered.substr(semi + 1), ',');
  if (f.size() != 12) return corrupt(type, "wrong number of fields");
  Inspva v;
  const ParsedInteger week = parse_integer(f[0]);
  if (week.status != NumberStatus::ok || week.value < 0 || week.value > 10000)
    return corrupt(type, "bad GPS week");
  v.week = static_cast<int>(week.value);
  double vals[10];
  for (int k = 0; k < 10; ++k) {
    const auto x = number_or_nullopt(f[static_cast<std::size_t>(k + 1)]);
    if (!x) return corrupt(type, "bad number in field " + std::to_string(k + 2));
    vals[k] = *x;
  }
  v.seconds_of_week = vals[0];
  v.lat_deg = vals[1];
  v.lon_deg = vals[2];
  v.height_m = vals[3];
  v.v_north_m_s = vals[4];
  v.v_east_m_s = vals[5];
  v.v_up_m_s = vals[6];
  v.roll_deg = vals[7];
  v.pitch_deg = vals[8];
  v.azimuth_deg = vals[9];
  v.status = std::string(f[11]);
  if (v.seconds_of_week < 0 || v.seconds_of_week >= 604800.0)
    return corrupt(type, "bad seconds of week");
  if (std::abs(v.lat_deg) > 90 || std::abs(v.lon_deg) > 360) return corrupt(type, "bad position");
  if (std::abs(v.roll_deg) > 180 || std::abs(v.pitch_deg) > 90 || v.azimuth_deg < -360 ||
      v.azimuth_deg > 360)
    return corrupt(type, "bad attitude");
  ParseResult r;
  r.status = Status::ok;
  r.type = type;
  r.inspva = v;
  return r;
}

}  // namespace tcal::novatel
