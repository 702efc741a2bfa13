#pragma once
// Shared helpers of the NMEA tests: sentences framed with their checksum,
// computed here independently of the parser (std::accumulate), times of day
// as NMEA writes them, and civil instants.
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <numeric>
#include <string>

#include "tcal/utc_time.hpp"

namespace tcal::test {

/// "$" + body + "*hh": hh the XOR of the body's bytes (NMEA 0183 §5.3).
inline std::string framed(const std::string& body) {
  const unsigned x = std::accumulate(body.begin(), body.end(), 0u, [](unsigned a, char c) {
    return a ^ static_cast<unsigned char>(c);
  });
  char buf[8];
  std::snprintf(buf, sizeof buf, "*%02X", x);
  return "$" + body + buf;
}

/// hhmmss.ss of a time of day; from 86400 s on, the leap second 23:59:60.
inline std::string hhmmss(double tod) {
  char buf[32];
  if (tod >= 86400) {
    std::snprintf(buf, sizeof buf, "2359%05.2f", tod - 86340);
    return buf;
  }
  const int h = static_cast<int>(tod / 3600), m = static_cast<int>(tod / 60) % 60;
  std::snprintf(buf, sizeof buf, "%02d%02d%05.2f", h, m, tod - h * 3600 - m * 60);
  return buf;
}

/// Days × 86400 s of a date, in ns (tcal's time scale from 2017 on).
inline std::int64_t midnight(int y, int m, int d) {
  return days_from_civil(y, m, d) * 86400 * kNsPerS;
}

inline std::int64_t ns(double s) { return std::llround(s * 1e9); }

}  // namespace tcal::test
