// libFuzzer target: NMEA 0183 sentences and an NMEA INS log must parse or
// be rejected (corrupt lines counted, tcal::InputError for a log with no
// usable line) — never crash, hang, leak or throw anything else.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "tcal/error.hpp"
#include "tcal/ins_log.hpp"
#include "tcal/nmea.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  (void)tcal::nmea::parse_sentence(text);
  std::istringstream in(text);
  try {
    const tcal::InsLog log = tcal::read_ins_log(in, "fuzz.nmea");
    const tcal::InsInterpolator interp(log);
    (void)interp.at(log.attitude.front().t_utc_ns + 1);
  } catch (const tcal::InputError&) {
  }
  return 0;
}
