// libFuzzer target: the campaign description reader (simulate/study
// --config) must either give a configuration within its documented ranges
// or throw tcal::InputError; never crash, hang or let NaN in.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "tcal/campaign.hpp"
#include "tcal/error.hpp"
#include "tcal/json_file.hpp"
#include "tcal/rotation.hpp"

namespace {
void require(bool ok) {
  if (!ok) std::abort();
}
bool within(double v, double lo, double hi) {
  return std::isfinite(v) && v >= lo && v <= hi;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    tcal::JsonKeyPositions positions;
    const nlohmann::json j = tcal::parse_json(text, "fuzz.json", &positions);
    const tcal::CampaignConfig c =
        tcal::campaign_config_from_json(j, tcal::JsonChecker("fuzz.json", positions));
    require(c.sightings >= 1 && c.sightings <= 10000000);
    require(c.verification >= 1 && c.verification <= 10000000);
    require(within(c.tilt_deg, 0, 90) && within(c.vehicle_move_m, 0, 1e5));
    require(c.level.digit_mm_per_m > 0 && within(c.level.digit_mm_per_m, 0, 100));
    require(within(c.site.lat_deg, -90, 90) && within(c.site.h_m, -12e3, 1e7));
    require(!c.targets.empty());
    for (const auto& t : c.targets)
      require(within(t.range_m, 1, 2e7) && within(t.az_deg, -360, 720));
    require(tcal::is_rotation(c.truth.T_i_t, 1e-9));
    for (double term : c.truth.mount.term_rad) require(std::isfinite(term));
    require(within(c.noise.heading_deg, 0, 90) && within(c.noise.position_m, 0, 1e5));
  } catch (const tcal::InputError&) {
  }
  return 0;
}
