#pragma once
/// @file noise_model.hpp
/// Per-sighting measurement errors for the fine calibration (1σ, degrees
/// and metres), and the sensor-profile JSON that overrides the defaults.
///
/// Defaults describe the class of system of the paper (docs/noise-model.md):
/// a navigation-grade strapdown INS, an IR tracker with a 1°×1° field of
/// view, 19-bit encoders and GNSS-surveyed positions.

#include <nlohmann/json.hpp>
#include <string>

#include "tcal/json_file.hpp"
#include "tcal/options.hpp"

namespace tcal {

struct NoiseModel {
  double heading_deg = 0.02;        ///< INS heading
  double pitch_deg = 0.005;         ///< INS pitch
  double roll_deg = 0.005;          ///< INS roll
  double tracking_deg = 0.003;      ///< LOS centring on the target, each axis
  double encoder_deg = 0.001;       ///< each encoder (azimuth about its axis)
  double target_angle_deg = 0.001;  ///< target angles given directly, each axis on the sky
  double position_m = 1.0;          ///< vehicle and target positions, each axis

  /// The figures with the INS attitude σ (heading, pitch, roll) multiplied
  /// by `ins` and the line-of-sight σ (tracking, encoder, target angle,
  /// position) by `los`: the two groups whose scales the fine calibration
  /// estimates.
  NoiseModel scaled(double ins, double los) const;
};

/// The credible 1σ of the noise figure `field` ("heading_deg", ...,
/// "position_m"): [0, 90] for angles, [0, 1e5] for positions in metres;
/// beyond is a typo. Every face checks a figure against it.
NumberRange noise_figure_range(std::string_view field);

/// Reads a sensor profile: an object with any of the keys `heading_deg`,
/// `pitch_deg`, `roll_deg`, `tracking_deg`, `encoder_deg`, `target_angle_deg`
/// (numbers in [0, 90]), `position_m` (in [0, 1e5]), `format` and `comment`,
/// over `base`. An unknown key (with the closest known one suggested) or a
/// bad value throws tcal::InputError at the key; `pointer` is where the
/// profile sits in its file ("" for a profile file, "/noise" in a campaign).
NoiseModel noise_model_from_json(const nlohmann::json& j, const JsonChecker& in,
                                 const std::string& pointer, NoiseModel base = {});
/// As above, without positions (messages name `source` only).
NoiseModel noise_model_from_json(const nlohmann::json& j, const std::string& source,
                                 NoiseModel base = {});
NoiseModel read_noise_profile(const std::string& path, NoiseModel base = {});
nlohmann::json to_json(const NoiseModel& n);

}  // namespace tcal
