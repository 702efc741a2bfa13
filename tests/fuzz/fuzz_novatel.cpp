// libFuzzer target: NovAtel OEM ASCII lines (#INSPVAA, %INSPVASA) must parse
// or be rejected, never crash or throw. A valid CRC is appended to half of
// the inputs so that the field parser, not only the CRC check, is reached.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <sstream>
#include <string>

#include "tcal/error.hpp"
#include "tcal/ins_log.hpp"
#include "tcal/novatel.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  (void)tcal::novatel::parse_line(text);
  if (!text.empty() && text.find('\n') == std::string::npos) {
    char crc[16];
    std::snprintf(crc, sizeof crc, "*%08x", tcal::novatel::crc32(text.substr(1)));
    const auto r = tcal::novatel::parse_line(text + crc);
    if (r.inspva) (void)r.inspva->utc_ns();
  }
  std::istringstream in(text);
  try {
    (void)tcal::read_ins_log(in, "fuzz.log");
  } catch (const tcal::InputError&) {
  }
  return 0;
}
