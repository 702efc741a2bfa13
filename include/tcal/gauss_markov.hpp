#pragma once
/// @file gauss_markov.hpp
/// First-order Gauss–Markov noise for the simulators: sensor errors that
/// are not white at 50–100 Hz (a tracker's centring error, an INS attitude
/// error, a target's survey error drift slowly).
///
/// Conventions: unit variance; the caller scales by each source's 1σ. The
/// sequence x_{k+1} = ρ x_k + √(1 − ρ²) w_k with ρ = exp(−Δt/τ) is
/// stationary from the first draw (x_0 ~ N(0, 1)), its autocorrelation at
/// lag l is ρ^l and its integrated correlation time (1 + ρ)/(1 − ρ) samples.
#include <array>
#include <cmath>
#include <random>

namespace tcal {

/// `N` independent unit-variance Gauss–Markov sources.
template <std::size_t N>
class GaussMarkov {
 public:
  /// Correlation time `tau_s` (0 or less: white) at the sampling interval `dt_s`.
  GaussMarkov(double tau_s, double dt_s) : rho_(tau_s > 0 ? std::exp(-dt_s / tau_s) : 0.0) {}
  /// The next sample of every source.
  const std::array<double, N>& next(std::mt19937_64& rng) {
    std::normal_distribution<double> g(0.0, 1.0);
    const double innovation = std::sqrt(1.0 - rho_ * rho_);
    for (double& v : x_) v = started_ ? rho_ * v + innovation * g(rng) : g(rng);
    started_ = true;
    return x_;
  }
  double rho() const { return rho_; }

 private:
  double rho_;
  std::array<double, N> x_{};
  bool started_ = false;
};

}  // namespace tcal
