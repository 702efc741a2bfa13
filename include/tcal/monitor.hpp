#pragma once
/// @file monitor.hpp
/// In service (issue 29, part 3): a stored calibration watched over a
/// stream of sightings (docs/in-service.md, "monitor"). Each sighting gets
/// its squared normalised residual d² exactly as check() computes it (under
/// the noise at the calibration's variance factors plus the stored
/// covariance), and its squared normalised innovation: the residual
/// against the posterior of the stored calibration's error given the
/// stream so far (prior: the stored covariance; that error is constant
/// while the calibration holds), which, unlike d², is independent from
/// sighting to sighting under the null. A one-sided CUSUM on
/// innovation²/2 − 1 − k raises an alarm when it passes the threshold h
/// chosen for an in-control average run length ARL₀; a sliding window of the last N sightings
/// carries the information sum of check()'s correction fit (added and removed one sighting at a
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
  /// The CUSUM's reference value k (the allowance per sighting on
  /// innovation²/2 − 1), which has mean λ/2 under a shift of
  /// non-centrality λ per sighting: k is the allowance of the likelihood
  /// ratio of a scale change from 1 to s, ln s / (1 − 1/s) = 1 + k (s ≈ 5
  /// for k = 1). A larger k tolerates more model error (correlated noise,
  /// a mis-stated noise scale: docs/in-service.md) at the cost of small
  /// steps' delay.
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
  double normalized2 = 0.0;  ///< d² of the sighting (check()'s)
  /// Its squared normalised innovation: χ²₂ and independent of the others
  /// when the calibration holds (the first sighting's equals d²).
  double innovation2 = 0.0;
  /// What the CUSUM adds (before − 1 − k): −ln P(F(2, ν) > innovation² / 2ŝ),
  /// Exp(1) under the null, ŝ the noise scale ratio the calibration's ν0
  /// dof and the stream so far give (innovation² / 2 for given noise).
  double score = 0.0;
  double noise_scale = 1.0;                ///< ŝ before this sighting
  double statistic = 0.0;                  ///< the CUSUM after it
  std::size_t alarm = 0;                   ///< alarms so far (an alarm event: its number)
  std::optional<WindowEstimate> estimate;  ///< alarm and estimate events
};

/// The CUSUM's ARL from 0 for threshold `h` and reference `k` when its
/// innovation²/2 are Exp(1) (χ²₂ sightings): Brook & Evans' Markov chain on `states` states.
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
