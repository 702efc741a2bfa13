// libFuzzer target: the turntable log reader must read rows, count corrupt
// ones, or throw tcal::InputError for a bad header — nothing else.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "tcal/error.hpp"
#include "tcal/turntable_log.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  std::istringstream in(text);
  try {
    tcal::TurntableLogReader r(in, "fuzz.csv");
    tcal::CsvRow row;
    tcal::TurntableSample s;
    while (r.next(row, s))
      if (s.tracker_x_deg)
        (void)tcal::correct_for_tracker(s.encoder, *s.tracker_x_deg, *s.tracker_y_deg);
  } catch (const tcal::InputError&) {
  }
  return 0;
}
