#include "tcal/noise_model.hpp"

#include <cmath>
#include <utility>

#include "tcal/error.hpp"
#include "tcal/json_file.hpp"

namespace tcal {
namespace {
std::pair<const char*, double NoiseModel::*> const kFields[] = {
    {"heading_deg", &NoiseModel::heading_deg},   {"pitch_deg", &NoiseModel::pitch_deg},
    {"roll_deg", &NoiseModel::roll_deg},         {"tracking_deg", &NoiseModel::tracking_deg},
    {"encoder_deg", &NoiseModel::encoder_deg},   {"target_angle_deg", &NoiseModel::target_angle_deg},
    {"position_m", &NoiseModel::position_m}};
}

NoiseModel noise_model_from_json(const nlohmann::json& j, const std::string& source,
                                 NoiseModel base) {
  if (!j.is_object()) throw InputError(source, 0, 0, "a sensor profile must be a JSON object");
  for (const auto& [key, value] : j.items()) {
    bool known = false;
    for (const auto& [name, member] : kFields) {
      if (key != name) continue;
      known = true;
      if (!value.is_number() || !std::isfinite(value.get<double>()) || value.get<double>() < 0)
        throw InputError(source, 0, 0, "'" + key + "': expected a non-negative number");
      base.*member = value.get<double>();
    }
    if (!known && key != "format" && key != "comment")
      throw InputError(source, 0, 0, "'" + key + "': unknown noise figure");
  }
  return base;
}

NoiseModel read_noise_profile(const std::string& path, NoiseModel base) {
  return noise_model_from_json(read_json_file(path), path, base);
}

nlohmann::json to_json(const NoiseModel& n) {
  nlohmann::json j;
  for (const auto& [name, member] : kFields) j[name] = n.*member;
  return j;
}

}  // namespace tcal
