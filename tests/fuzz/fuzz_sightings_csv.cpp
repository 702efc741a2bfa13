// libFuzzer target: the sightings CSV reader must either parse or throw
// tcal::InputError — never crash, hang, leak or throw anything else.
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "tcal/error.hpp"
#include "tcal/sightings.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  for (const bool encoder : {false, true}) {
    std::istringstream in(text);
    try {
      tcal::CsvReader reader(in, "fuzz.csv");
      tcal::SightingParser parser(reader, {encoder, !encoder, 0.13});
      tcal::CsvRow row;
      while (reader.next(row)) (void)parser.parse(row);
    } catch (const tcal::InputError&) {
    }
  }
  return 0;
}
