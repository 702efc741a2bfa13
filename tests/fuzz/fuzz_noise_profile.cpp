// libFuzzer target: the sensor-profile reader (fine --noise) must either give
// noise figures within their documented ranges, which write and read back
// unchanged, or throw tcal::InputError.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "tcal/error.hpp"
#include "tcal/json_file.hpp"
#include "tcal/noise_model.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    tcal::JsonKeyPositions positions;
    const nlohmann::json j = tcal::parse_json(text, "fuzz.json", &positions);
    const tcal::NoiseModel n =
        tcal::noise_model_from_json(j, tcal::JsonChecker("fuzz.json", positions), "");
    for (double v : {n.heading_deg, n.pitch_deg, n.roll_deg, n.tracking_deg, n.encoder_deg,
                     n.target_angle_deg})
      if (!(std::isfinite(v) && v >= 0 && v <= 90)) std::abort();
    if (!(std::isfinite(n.position_m) && n.position_m >= 0 && n.position_m <= 1e5)) std::abort();
    const tcal::NoiseModel back = tcal::noise_model_from_json(tcal::to_json(n), "back");
    if (tcal::to_json(back) != tcal::to_json(n)) std::abort();
  } catch (const tcal::InputError&) {
  }
  return 0;
}
