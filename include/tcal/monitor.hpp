#pragma once
/// @file monitor.hpp
/// In service (issue 29, part 3): a stored calibration watched over a
/// stream of sightings (docs/in-service.md, "monitor"). Each sighting gets
/// its squared normalised residual d² exactly as check() computes it (under
/// the noise at the calibration's variance factors plus the stored
/// covariance); a one-sided CUSUM on d²/2 − 1 − k raises an alarm when it
/// passes the threshold h chosen for an in-control average run length
/// ARL₀; a sliding window of the last N sightings carries the information
/// sum of check()'s correction fit (added and removed one sighting at a
/// time), so that the correction (rotation and terms) is re-estimated at
/// every alarm and every M sightings. Memory is constant: nothing of a
/// sighting is kept beyond the window.
///
/// Conventions: degrees (s, m) at this interface, radians inside; the
/// correction as in check.hpp (δθ in frame t, T = exp([δθ]×) T̂).

#include <cstddef>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "tcal/check.hpp"

namespace tcal {

/// The monitor's settings.
struct MonitorOptions {
  /// In-control average run length of the CUSUM, in sightings: the mean
  /// number of sightings between false alarms when the calibration holds
  /// and the sightings are independent (docs/in-service.md).
  double arl0 = 1e7;
  /// The CUSUM's reference value k (the allowance per sighting on d²/2 − 1).
  /// d²/2 has mean 1 + λ/2 under a shift of non-centrality λ per sighting;
  /// k is the allowance of the likelihood ratio of a scale change of d²/2
  /// from 1 to s, ln s / (1 − 1/s) = 1 + k (s ≈ 5, λ ≈ 8 for k = 1). It also absorbs the stored
  /// calibration's own error, which every sighting shares and which raises
  /// the mean of d²/2 a little (docs/in-service.md): at k = 1 a rise of
  /// 0.15 halves ARL₀, at k = 0.5 it divides it by 7.
  double k = 1.0;
  /// Sightings in the sliding window of the correction estimate (≥ 3).
  std::size_t window = 600;
  /// An estimate every `every` sightings (0: at alarms and at the end only).
  std::size_t every = 0;
  /// Check's options: the extra terms of the correction (IE by default).
  CheckOptions check;
};

/// The correction fitted over the window (check()'s fit over its sightings).
struct WindowEstimate {
  std::size_t sightings = 0;  ///< in the window
  /// The window's χ² under the stored calibration (check()'s statistic) and
  /// its dof (2 × sightings).
  double chi2 = 0.0;
  int dof = 0;
  std::vector<CheckParameter> correction;
  std::optional<std::size_t> moved_most;
  std::vector<std::string> notes;
};

/// What one sighting gave.
struct MonitorEvent {
  enum class Kind { sighting, alarm, estimate };
  Kind kind = Kind::sighting;
  std::size_t index = 0;  ///< 1-based count of the sighting in the stream
  std::string id;
  double normalized2 = 0.0;  ///< d² of the sighting
  double statistic = 0.0;    ///< the CUSUM after it
  std::size_t alarm = 0;     ///< alarms so far (an alarm event: its number)
  std::optional<WindowEstimate> estimate;  ///< alarm and estimate events
};

/// The CUSUM's ARL from 0 for threshold `h` and reference `k` when d²/2 is
/// Exp(1) (χ²₂ sightings): Brook & Evans' Markov chain on `states` states.
double cusum_arl(double h, double k, int states = 300);
/// The threshold h whose cusum_arl() is `arl0` (bisection).
double cusum_threshold(double arl0, double k);

/// The monitor: fed one sighting at a time (encoder and target required).
class Monitor {
 public:
  /// Throws tcal::InputError for a coarse calibration, a window under 3, an
  /// ARL₀ not above 1 or a negative k.
  Monitor(const Calibration& cal, const StoredUncertainty& u, MonitorOptions options = {});
  ~Monitor();
  Monitor(Monitor&&) noexcept;
  Monitor& operator=(Monitor&&) noexcept;

  /// Feeds one sighting. Returns its events: the sighting's own (always
  /// first), then an alarm when the CUSUM passed h (one an episode: the
  /// next alarm needs the CUSUM back at 0 first),
  /// then an estimate at an alarm or every `every` sightings. Throws
  /// tcal::InputError for a sighting without encoder or target.
  std::vector<MonitorEvent> feed(const Sighting& s);
  /// The correction over the window now (empty fit under 3 sightings).
  WindowEstimate estimate() const;

  double threshold() const;
  double statistic() const;
  std::size_t count() const;
  std::size_t alarms() const;
  std::optional<std::size_t> first_alarm() const;
  std::size_t window_size() const;
  /// Bytes of the monitor's per-sighting state (the window's ring): fixed
  /// at construction, whatever the stream's length.
  std::size_t state_bytes() const;
  const MonitorOptions& options() const;

  /// One JSON line's object of an event (docs/in-service.md).
  nlohmann::ordered_json to_json(const MonitorEvent& e) const;
  /// The summary at the end: counts, the alarms, the detector, the window's
  /// estimate, exit_status 0 (no alarm) or 3.
  nlohmann::ordered_json summary() const;

 private:
  struct State;
  std::unique_ptr<State> st_;
};

}  // namespace tcal
