// libFuzzer target: the TPOINT reader must either read sightings or throw
// tcal::InputError — never crash, hang, leak or throw anything else — and
// what it reads must keep its contract: finite angles, azimuths in [0, 360),
// elevations in [−90, 90], ids 1, 2, … on increasing lines.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "tcal/error.hpp"
#include "tcal/tpoint.hpp"

namespace {

void check(const tcal::AzElDeg& d) {
  if (!(d.az_deg >= 0 && d.az_deg < 360) || !(std::abs(d.el_deg) <= 90)) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  std::size_t seen = 0, last_line = 0;
  try {
    const std::size_t n =
        tcal::for_each_tpoint_sighting(in, "fuzz.dat", [&](const tcal::Sighting& s) {
          if (!s.target_n || !s.encoder || s.line <= last_line || s.id != std::to_string(++seen))
            std::abort();
          check(*s.target_n);
          check(*s.encoder);
          last_line = s.line;
        });
    if (n != seen || n == 0) std::abort();
  } catch (const tcal::InputError&) {
  }
  return 0;
}
