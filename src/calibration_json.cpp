#include "tcal/calibration_json.hpp"

#include <Eigen/Dense>
#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/atomic_file.hpp"
#include "tcal/csv.hpp"  // format_fixed
#include "tcal/error.hpp"
#include "tcal/input_file.hpp"
#include "tcal/json_file.hpp"
#include "tcal/version.hpp"

namespace tcal {
namespace {

constexpr double kMaxMountTermDeg = 10.0;

using json = nlohmann::json;
using ordered_json = nlohmann::ordered_json;

class Checker {
 public:
  Checker(const std::string& text, const std::string& source) : text_(text), source_(source) {}
  [[noreturn]] void fail(const std::string& key, const std::string& msg) const {
    const TextPosition l = key_position(text_, key);
    throw InputError(source_, l.line, l.column, "'" + key + "': " + msg);
  }
  double number(const json& j, const std::string& key) const {
    if (!j.is_number()) fail(key, "expected a number");
    const double v = j.get<double>();
    if (!std::isfinite(v)) fail(key, "not finite");
    return v;
  }
  /// A number in [-limit, limit] degrees.
  double degrees_within(const json& j, const std::string& key, double limit) const {
    const double v = number(j, key);
    // A huge value in %g: format_fixed would print hundreds of digits.
    if (std::abs(v) > limit)
      fail(key, fmt::format("{} is outside [-{:g}, {:g}] degrees",
                            std::abs(v) < 1e9 ? format_fixed(v, 6) : fmt::format("{:g}", v), limit,
                            limit));
    return v;
  }

 private:
  const std::string& text_;
  const std::string& source_;
};

}  // namespace

namespace {

/// format, version and kind.
CalibrationKind read_kind(const json& j, const Checker& c, const std::string& source) {
  if (!j.is_object()) throw InputError(source, 1, 1, "a calibration must be a JSON object");
  if (!j.contains("format")) throw InputError(source, 1, 1, "missing key 'format'");
  if (j["format"] != kCalibrationFormat)
    c.fail("format", std::string("expected \"") + kCalibrationFormat + "\"");
  if (!j.contains("version")) throw InputError(source, 1, 1, "missing key 'version'");
  if (!j["version"].is_number_integer() || j["version"].get<long long>() != kCalibrationVersion)
    c.fail("version", fmt::format("unsupported version {} (this tcal reads version {})",
                                  j["version"].dump(), kCalibrationVersion));
  if (!j.contains("kind")) throw InputError(source, 1, 1, "missing key 'kind'");
  if (j["kind"] == "fine") return CalibrationKind::fine;
  if (j["kind"] != "coarse") c.fail("kind", "expected \"fine\" or \"coarse\", got " + j["kind"].dump());
  return CalibrationKind::coarse;

}

/// T_i_t, and for a coarse file its offsets.
void read_rotation(const json& j, const Checker& c, const std::string& source, Calibration& cal) {
  if (!j.contains("T_i_t")) throw InputError(source, 1, 1, "missing key 'T_i_t'");
  const json& m = j["T_i_t"];
  if (!m.is_array() || m.size() != 3) c.fail("T_i_t", "expected 3 rows of 3 numbers");
  for (int r = 0; r < 3; ++r) {
    if (!m[r].is_array() || m[r].size() != 3) c.fail("T_i_t", "expected 3 rows of 3 numbers");
    for (int k = 0; k < 3; ++k) cal.T_i_t(r, k) = c.number(m[r][k], "T_i_t");
  }
  if (!is_rotation(cal.T_i_t, 1e-9))
    c.fail("T_i_t", fmt::format("not a rotation (|RᵀR − I| = {:.3g}, det = {:.12g})",
                                orthogonality_error(cal.T_i_t), cal.T_i_t.determinant()));

  if (cal.kind == CalibrationKind::coarse) {
    if (!j.contains("coarse") || !j["coarse"].is_object())
      throw InputError(source, 1, 1, "a coarse calibration needs the object 'coarse'");
    const json& co = j["coarse"];
    for (const char* key : {"delta_pitch_deg", "delta_roll_deg"})
      if (!co.contains(key)) c.fail("coarse", std::string("missing key '") + key + "'");
    // The turntable's tilt against the INS: beyond 90° it is no mounting
    // (and would be used by display and guide as it stands).
    cal.delta_pitch_deg = c.degrees_within(co["delta_pitch_deg"], "delta_pitch_deg", 90.0);
    cal.delta_roll_deg = c.degrees_within(co["delta_roll_deg"], "delta_roll_deg", 90.0);
  }
}

void read_mount(const json& j, const Checker& c, Calibration& cal) {
  if (j.contains("mount")) {
    const json& mo = j["mount"];
    if (!mo.is_object()) c.fail("mount", "expected an object of terms in degrees");
    for (const auto& [key, value] : mo.items()) {
      bool known = false;
      for (int t = 0; t < kMountTermCount; ++t) {
        if (key == std::string(mount_term_name(static_cast<MountTerm>(t))) + "_deg") {
          // Axis errors are arcminutes; 10° is no turntable tcal can model
          // with small rigorous terms (and CA near 90° has no inverse).
          const double v = c.degrees_within(value, key, kMaxMountTermDeg);
          cal.mount.term_rad[t] = deg_to_rad(v);
          known = true;
        }
      }
      if (!known) c.fail(key, "unknown mount term (known: " + mount_term_names() + ", each _deg)");
    }
  }
}

/// The lever arm (SPEC 5.2) and the `time` block (SPEC 5.1).
void read_lever_arm_and_time(const json& j, const Checker& c, Calibration& cal) {
  auto vector3 = [&](const char* key) {
    const json& v = j[key];
    if (!v.is_array() || v.size() != 3) c.fail(key, "expected 3 numbers");
    return Eigen::Vector3d(c.number(v[0], key), c.number(v[1], key), c.number(v[2], key));
  };
  if (j.contains("lever_arm_i_m")) {
    cal.lever_arm_i_m = vector3("lever_arm_i_m");
    if (cal.lever_arm_i_m.norm() > 1000.0)
      c.fail("lever_arm_i_m", "a lever arm over 1 km is not a turntable on a vehicle");
  }
  if (j.contains("lever_arm_sigma_m")) cal.lever_arm_sigma_m = vector3("lever_arm_sigma_m");
  if (j.contains("time")) {
    const json& t = j["time"];
    if (!t.is_object()) c.fail("time", "expected an object with 'latency_s'");
    for (const auto& [key, value] : t.items()) {
      if (key == "latency_s") {
        cal.latency_s = c.number(value, key);
        if (std::abs(cal.latency_s) > 10.0) c.fail(key, "a latency over 10 s is not a clock offset tcal can model");
      } else if (key == "latency_sigma_s") {
        cal.latency_sigma_s = c.number(value, key);
        if (*cal.latency_sigma_s < 0) c.fail(key, "a standard deviation cannot be negative");
      } else {
        c.fail(key, "unknown key in 'time' (known: latency_s, latency_sigma_s)");
      }
    }
  }
}

}  // namespace

Calibration parse_calibration(const std::string& text, const std::string& source) {
  const json j = parse_json(text, source);
  const Checker c(text, source);
  Calibration cal;
  cal.kind = read_kind(j, c, source);
  read_rotation(j, c, source, cal);
  read_mount(j, c, cal);
  read_lever_arm_and_time(j, c, cal);
  for (const auto& [key, value] : j.items())
    if (key != "format" && key != "version" && key != "kind" && key != "T_i_t" && key != "mount" &&
        key != "coarse" && key != "angles_deg" && key != "time" && key != "lever_arm_i_m" &&
        key != "lever_arm_sigma_m")
      cal.extra[key] = value;
  if (j.contains("coarse")) cal.extra["coarse"] = j["coarse"];
  return cal;
}

Calibration read_calibration(const std::string& path) {
  return parse_calibration(read_text_file(path), path);
}

std::string calibration_to_json(const Calibration& cal) {
  ordered_json j;
  j["format"] = kCalibrationFormat;
  j["version"] = kCalibrationVersion;
  j["kind"] = to_string(cal.kind);
  j["T_i_t"] = ordered_json::array();
  for (int r = 0; r < 3; ++r)
    j["T_i_t"].push_back({cal.T_i_t(r, 0), cal.T_i_t(r, 1), cal.T_i_t(r, 2)});
  const EulerRad e = matrix_to_euler(cal.T_i_t);
  j["angles_deg"] = {{"alpha", rad_to_deg(e.alpha_rad)},
                     {"beta", rad_to_deg(e.beta_rad)},
                     {"gamma", rad_to_deg(e.gamma_rad)}};
  ordered_json mount = ordered_json::object();
  for (int t = 0; t < kMountTermCount; ++t)
    mount[std::string(mount_term_name(static_cast<MountTerm>(t))) + "_deg"] =
        rad_to_deg(cal.mount.term_rad[t]);
  j["mount"] = mount;
  ordered_json coarse = cal.extra.contains("coarse") ? ordered_json(cal.extra["coarse"])
                                                     : ordered_json::object();
  if (cal.kind == CalibrationKind::coarse) {
    coarse["delta_pitch_deg"] = cal.delta_pitch_deg;
    coarse["delta_roll_deg"] = cal.delta_roll_deg;
  }
  if (!coarse.empty()) j["coarse"] = coarse;
  if (cal.latency_s != 0.0 || cal.latency_sigma_s) {
    ordered_json t = {{"latency_s", cal.latency_s}};
    if (cal.latency_sigma_s) t["latency_sigma_s"] = *cal.latency_sigma_s;
    j["time"] = t;
  }
  if (!cal.lever_arm_i_m.isZero() || cal.lever_arm_sigma_m)
    j["lever_arm_i_m"] = {cal.lever_arm_i_m.x(), cal.lever_arm_i_m.y(), cal.lever_arm_i_m.z()};
  if (cal.lever_arm_sigma_m)
    j["lever_arm_sigma_m"] = {cal.lever_arm_sigma_m->x(), cal.lever_arm_sigma_m->y(),
                              cal.lever_arm_sigma_m->z()};
  for (const auto& [key, value] : cal.extra.items())
    if (key != "coarse") j[key] = value;
  return j.dump(2) + "\n";
}

void write_calibration(const Calibration& cal, const std::string& path) {
  write_file_atomically(path, calibration_to_json(cal));
}

}  // namespace tcal
