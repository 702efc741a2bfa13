// libFuzzer target: the plan reader (simulate --plan) must either give the
// plan's stops or throw tcal::InputError — never crash, hang, leak or throw
// anything else — and what it gives must keep its contract: at least one
// calibration stop, every stop's target one of the config's, its attitude
// and vehicle position finite and within the sightings reader's ranges.
// The config is the bundled example's (examples/campaign/config.json: its
// site and two targets), the one the seed plans were made with.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <sstream>
#include <string>

#include "tcal/campaign.hpp"
#include "tcal/error.hpp"
#include "tcal/geodesy.hpp"

namespace {

bool within(double v, double lo, double hi) { return std::isfinite(v) && v >= lo && v <= hi; }

tcal::CampaignConfig example_config() {
  tcal::CampaignConfig cfg;
  cfg.site = {43.88, 125.35, 220.0};
  cfg.targets = {tcal::CampaignTarget{239.712, 10000.0, -20.0},
                 tcal::CampaignTarget{1.01, 12000.0, 100.0}};
  return cfg;
}

void check(const tcal::CampaignStop& s, std::size_t targets) {
  if (s.target >= targets || !within(s.attitude.heading_deg, -360, 720) ||
      !within(s.attitude.pitch_deg, -90, 90) || !within(s.attitude.roll_deg, -180, 180) ||
      !within(s.vehicle.lat_deg, -90, 90) || !within(s.vehicle.lon_deg, -540, 540) ||
      !within(s.vehicle.h_m, tcal::kMinHeightM, tcal::kMaxHeightM))
    std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const tcal::CampaignConfig cfg = example_config();
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const tcal::PlanStops p = tcal::plan_stops_from_csv(in, "fuzz.csv", cfg);
    if (p.calibration.empty()) std::abort();
    for (const auto& s : p.calibration) check(s, cfg.targets.size());
    for (const auto& s : p.verification) check(s, cfg.targets.size());
  } catch (const tcal::InputError&) {
  }
  return 0;
}
