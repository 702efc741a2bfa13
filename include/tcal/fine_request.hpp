#pragma once
/// @file fine_request.hpp
/// The options of `tcal fine` as a user gives them, and the one function
/// that checks them and builds the fit's options (FineOptions) and the
/// sightings reader's requirements from them. The command line and the
/// Python `tcal.fine()` both fill a FineRequest and call fine_setup(): a
/// bad value gets one message, naming the option as the face spells it
/// (options.hpp).
///
/// Conventions: degrees, seconds and metres, as at every interface; the
/// lever arm in frame i (SPEC 5.2), the latency INS time minus turntable
/// time (SPEC 5.1).

#include <Eigen/Core>
#include <array>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tcal/calibration.hpp"
#include "tcal/fine.hpp"
#include "tcal/options.hpp"
#include "tcal/sightings.hpp"

namespace tcal {

/// What is asked of the fine calibration, unchecked. The keys of the
/// options are the members' names (option_name() spells them per face).
struct FineRequest {
  std::string method = "ml";  ///< ml, svd or paper (eq11)
  std::string terms = "auto";  ///< auto, none, all or a list (IE,CA,...)
  std::string format = "csv";  ///< csv or tpoint
  bool robust = true;
  bool given_noise = false;
  /// Sensor profile: a file, or its JSON (`noise_source` names it).
  std::optional<std::string> noise_file;
  std::optional<nlohmann::json> noise;
  std::string noise_source = "noise";
  /// Noise figures over the profile's, 1σ: INS heading, pitch, roll, the
  /// tracking, the encoders, a target's angles (deg), positions (m).
  std::optional<double> sigma_heading, sigma_pitch, sigma_roll, sigma_tracking, sigma_encoder,
      sigma_target, sigma_position;
  /// A coarse calibration whose elevation zero seeds IE: a file or one read.
  std::optional<std::string> coarse_file;
  std::optional<Calibration> coarse;
  /// TERM=DEG or TERM=none each (parse_term_prior()).
  std::vector<std::string> term_prior;
  std::optional<Eigen::Vector3d> lever_arm;  ///< frame i, m; none: 0
  bool estimate_lever_arm = false;
  std::optional<double> latency;  ///< s; none: estimated from INS rates, else 0
  double refraction_k = 0.0;
  double wavelength_um = kDefaultWavelengthUm;
  unsigned seed = 1;
};

/// A checked request: the fit's options, what the sightings reader needs,
/// and the input format.
struct FineSetup {
  FineOptions options;
  SightingRequirements requirements;
  bool tpoint = false;  ///< the input is a TPOINT data file
};

/// The allowed intervals of the request's numbers.
inline constexpr NumberRange kLatencyRangeS{-10.0, 10.0};

/// Checks `request` and builds its setup; throws tcal::InputError naming
/// the option as `face` spells it (a file named by an option: at its line
/// and column) for anything it refuses. Reads the noise profile and the
/// coarse calibration files it names.
FineSetup fine_setup(const FineRequest& request, OptionFace face);

}  // namespace tcal
