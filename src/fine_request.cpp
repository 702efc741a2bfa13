// The one check of `tcal fine`'s options (fine_request.hpp).
#include "tcal/fine_request.hpp"

#include <fmt/format.h>

#include <tuple>
#include <utility>

#include "tcal/calibration_json.hpp"
#include "tcal/celestial.hpp"
#include "tcal/error.hpp"
#include "tcal/geodesy.hpp"
#include "tcal/lever_arm.hpp"
#include "tcal/noise_model.hpp"

namespace tcal {

FineSetup fine_setup(const FineRequest& r, OptionFace face) {
  const auto name = [face](std::string_view key) { return option_name(key, face); };
  FineSetup out;
  FineOptions& fo = out.options;
  fo.method = parse_fine_method(r.method, name("method"));
  fo.robust = r.robust && fo.method != FineMethod::paper;
  fo.estimate_noise = !r.given_noise;
  fo.seed = r.seed;
  parse_term_selection(r.terms, fo.terms, fo.term_list, name("terms"));
  if (fo.method != FineMethod::ml && r.terms != "auto" && r.terms != "none")
    throw InputError(fmt::format("{}: mount terms are fitted by {} ml only", name("terms"),
                                 name("method")));
  if (fo.method != FineMethod::ml) fo.terms = TermSelection::none;
  apply_term_priors(r.term_prior, fo, name("term_prior"));
  // Each figure flag: its value, its place in the model, its key, its field.
  const std::tuple<const std::optional<double>&, double NoiseModel::*, const char*, const char*>
      figures[] = {{r.sigma_heading, &NoiseModel::heading_deg, "sigma_heading", "heading_deg"},
                   {r.sigma_pitch, &NoiseModel::pitch_deg, "sigma_pitch", "pitch_deg"},
                   {r.sigma_roll, &NoiseModel::roll_deg, "sigma_roll", "roll_deg"},
                   {r.sigma_tracking, &NoiseModel::tracking_deg, "sigma_tracking", "tracking_deg"},
                   {r.sigma_encoder, &NoiseModel::encoder_deg, "sigma_encoder", "encoder_deg"},
                   {r.sigma_target, &NoiseModel::target_angle_deg, "sigma_target",
                    "target_angle_deg"},
                   {r.sigma_position, &NoiseModel::position_m, "sigma_position", "position_m"}};
  for (const auto& [value, member, key, field] : figures)
    if (value) checked_in(*value, noise_figure_range(field), name(key));
  if (r.format != "csv" && r.format != "tpoint")
    throw InputError(fmt::format("{}: expected csv or tpoint, got '{}'", name("format"), r.format));
  out.tpoint = r.format == "tpoint";
  SightingRequirements& req = out.requirements;
  req.encoder = req.target = true;
  req.refraction_k =
      checked_in(r.refraction_k, {-kMaxRefractionK, kMaxRefractionK}, name("refraction_k"));
  req.wavelength_um =
      checked_in(r.wavelength_um, {kMinWavelengthUm, kMaxWavelengthUm}, name("wavelength_um"));
  if (r.lever_arm) {
    validate_lever_arm(*r.lever_arm, name("lever_arm"));
    req.lever_arm_i_m = *r.lever_arm;
  }
  fo.lever_arm_i_m = req.lever_arm_i_m;
  fo.estimate_lever_arm = r.estimate_lever_arm;
  if (r.latency) fo.latency_s = checked_in(*r.latency, kLatencyRangeS, name("latency"));
  // The files last, once every value is known good: a FIFO or <(...) is
  // read once, and a bad flag should not cost it.
  if (r.noise_file) fo.noise = read_noise_profile(*r.noise_file, fo.noise);
  if (r.noise) fo.noise = noise_model_from_json(*r.noise, r.noise_source, fo.noise);
  for (const auto& [value, member, key, field] : figures)
    if (value) fo.noise.*member = *value;  // over the profile's
  if (r.coarse_file) fo.mount_seed[MountTerm::IE] = read_calibration(*r.coarse_file).mount[MountTerm::IE];
  if (r.coarse) fo.mount_seed[MountTerm::IE] = r.coarse->mount[MountTerm::IE];
  return out;
}

}  // namespace tcal
