#include "tcal/noise_model.hpp"

#include <cmath>
#include <string_view>
#include <utility>

#include "tcal/error.hpp"
#include "tcal/json_file.hpp"

namespace tcal {

NoiseModel NoiseModel::scaled(double ins, double los) const {
  NoiseModel n = *this;
  n.heading_deg *= ins;
  n.pitch_deg *= ins;
  n.roll_deg *= ins;
  n.tracking_deg *= los;
  n.encoder_deg *= los;
  n.target_angle_deg *= los;
  n.position_m *= los;
  return n;
}
namespace {
std::pair<const char*, double NoiseModel::*> const kFields[] = {
    {"heading_deg", &NoiseModel::heading_deg}, {"pitch_deg", &NoiseModel::pitch_deg},
    {"roll_deg", &NoiseModel::roll_deg},       {"tracking_deg", &NoiseModel::tracking_deg},
    {"encoder_deg", &NoiseModel::encoder_deg}, {"target_angle_deg", &NoiseModel::target_angle_deg},
    {"position_m", &NoiseModel::position_m}};
}

NumberRange noise_figure_range(std::string_view field) {
  return {0.0, field == "position_m" ? 1e5 : 90.0};
}

NoiseModel noise_model_from_json(const nlohmann::json& j, const JsonChecker& in,
                                 const std::string& pointer, NoiseModel base) {
  if (!j.is_object()) in.fail(pointer, "a sensor profile must be a JSON object");
  in.expect_keys(j, pointer,
                 {"format", "comment", "heading_deg", "pitch_deg", "roll_deg", "tracking_deg",
                  "encoder_deg", "target_angle_deg", "position_m"});
  for (const auto& [name, member] : kFields) {
    const NumberRange r = noise_figure_range(name);
    base.*member = in.number(j, pointer, name, base.*member, r.lo, r.hi);
  }
  return base;
}

NoiseModel noise_model_from_json(const nlohmann::json& j, const std::string& source,
                                 NoiseModel base) {
  return noise_model_from_json(j, JsonChecker(source, {}), "", base);
}

NoiseModel read_noise_profile(const std::string& path, NoiseModel base) {
  JsonKeyPositions positions;
  const nlohmann::json j = read_json_file(path, &positions);
  if (!j.is_object()) throw InputError(path, 1, 1, "a sensor profile must be a JSON object");
  return noise_model_from_json(j, JsonChecker(path, std::move(positions)), "", base);
}

nlohmann::json to_json(const NoiseModel& n) {
  nlohmann::json j;
  for (const auto& [name, member] : kFields) j[name] = n.*member;
  return j;
}

}  // namespace tcal
