// libFuzzer target: the calibration JSON reader must either load a valid
// calibration (a rotation to 1e-9) or throw tcal::InputError.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "tcal/calibration_json.hpp"
#include "tcal/error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const tcal::Calibration c = tcal::parse_calibration(text, "fuzz.json");
    if (!tcal::is_rotation(c.T_i_t, 1e-9)) std::abort();  // the reader let a non-rotation in
    // A loaded calibration writes and reads back to the same matrix.
    const tcal::Calibration back = tcal::parse_calibration(tcal::calibration_to_json(c), "back");
    if (back.T_i_t != c.T_i_t) std::abort();
  } catch (const tcal::InputError&) {
  }
  return 0;
}
