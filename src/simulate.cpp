#include "tcal/simulate.hpp"

#include <array>
#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/error.hpp"
#include "tcal/gauss_markov.hpp"
#include "tcal/pointing.hpp"

namespace tcal {

Sighting simulate_sighting(const Calibration& truth, const TruePose& pose, const NoiseModel& nm,
                           std::mt19937_64& rng, const std::string& id) {
  std::normal_distribution<double> g(0.0, 1.0);
  const Eigen::Vector3d u_n = direction_from_azel(pose.target_n);
  Eigen::Vector3d v_t = truth.T_n_t(pose.attitude) * u_n;
  // Tracker: the LOS sits off the target by a random tangent vector.
  const AzElDeg at = azel_from_direction(v_t);
  const double A = deg_to_rad(at.az_deg), E = deg_to_rad(at.el_deg);
  const Eigen::Vector3d e_az(std::cos(A), -std::sin(A), 0);
  const Eigen::Vector3d e_el(-std::sin(E) * std::sin(A), -std::sin(E) * std::cos(A), std::cos(E));
  const double st = deg_to_rad(nm.tracking_deg);
  v_t = (v_t + st * g(rng) * e_az + st * g(rng) * e_el).normalized();
  AzElDeg enc = truth.mount.encoder_from_los(v_t);
  enc.az_deg = wrap_0_360_deg(enc.az_deg + nm.encoder_deg * g(rng));
  enc.el_deg += nm.encoder_deg * g(rng);

  Sighting s;
  s.id = id;
  s.encoder = enc;
  s.attitude = {wrap_0_360_deg(pose.attitude.heading_deg + nm.heading_deg * g(rng)),
                pose.attitude.pitch_deg + nm.pitch_deg * g(rng),
                pose.attitude.roll_deg + nm.roll_deg * g(rng)};
  // Target angle error as an arc on the sky in each axis.
  const double ce = std::max(std::cos(deg_to_rad(pose.target_n.el_deg)), 1e-9);
  s.target_n = AzElDeg{wrap_0_360_deg(pose.target_n.az_deg + nm.target_angle_deg * g(rng) / ce),
                       pose.target_n.el_deg + nm.target_angle_deg * g(rng)};
  return s;
}

std::vector<TruePose> field_poses(std::mt19937_64& rng, int count, double target_az_deg,
                                  double tilt_deg, int targets, double max_el_deg) {
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<TruePose> poses;
  for (int k = 0; k < count; ++k) {
    TruePose p;
    p.attitude = {wrap_0_360_deg(360.0 * k / count + 20.0 * u(rng)), tilt_deg * u(rng),
                  tilt_deg * u(rng)};
    const int t = k % std::max(targets, 1);
    p.target_n = {wrap_0_360_deg(target_az_deg + 360.0 * t / std::max(targets, 1)),
                  targets > 1 ? max_el_deg * (0.5 + 0.5 * u(rng)) * (t % 2 ? 1 : 0.3)
                              : -0.118 + 0.05 * u(rng)};
    poses.push_back(p);
  }
  return poses;
}

Attitude track_attitude(const TrackConfig& c, double t, Eigen::Vector3d* rate) {
  const double two_pi = 2.0 * kPi;
  const double wy = two_pi / c.yaw_period_s, wp = two_pi / c.pitch_period_s,
               wr = two_pi / c.roll_period_s;
  // Heading = start + ∫ A sin(ω t) dt: the yaw rate swings ±A both ways.
  const double H = c.start_heading_deg + c.yaw_rate_amplitude_deg_s / wy * (1.0 - std::cos(wy * t));
  if (rate)
    *rate = {c.yaw_rate_amplitude_deg_s * std::sin(wy * t),
             c.pitch_amplitude_deg * wp * std::cos(wp * t), c.roll_amplitude_deg * wr * std::cos(wr * t)};
  return {wrap_0_360_deg(H), c.pitch_amplitude_deg * std::sin(wp * t),
          c.roll_amplitude_deg * std::sin(wr * t)};
}

std::vector<Sighting> simulate_track(const Calibration& truth, const TrackConfig& c,
                                     std::mt19937_64& rng, std::vector<TruePose>* poses) {
  if (!(c.rate_hz > 0) || !(c.duration_s > 0) || c.targets.empty() || !(c.segment_s > 0))
    throw InputError("simulate_track: rate, duration and segment must be positive, targets given");
  const double dt = 1.0 / c.rate_hz;
  GaussMarkov<9> gm(c.correlation_time_s, dt);
  std::normal_distribution<double> g(0.0, 1.0);
  const NoiseModel& nm = c.noise;
  std::vector<Sighting> out;
  const auto n = static_cast<std::size_t>(c.duration_s * c.rate_hz);
  for (std::size_t k = 0; k < n; ++k) {
    const double t = static_cast<double>(k) * dt;
    const auto target = c.targets[static_cast<std::size_t>(t / c.segment_s) % c.targets.size()];
    const Attitude att = track_attitude(c, t);
    const auto e = gm.next(rng);
    // The LOS at the true instant, off the target by the tracker error.
    Eigen::Vector3d v_t = truth.T_n_t(att) * direction_from_azel(target);
    const AzElDeg at = azel_from_direction(v_t);
    const double A = deg_to_rad(at.az_deg), E = deg_to_rad(at.el_deg);
    const Eigen::Vector3d e_az(std::cos(A), -std::sin(A), 0);
    const Eigen::Vector3d e_el(-std::sin(E) * std::sin(A), -std::sin(E) * std::cos(A), std::cos(E));
    const double st = deg_to_rad(nm.tracking_deg);
    v_t = (v_t + st * e[0] * e_az + st * e[1] * e_el).normalized();
    AzElDeg enc = truth.mount.encoder_from_los(v_t);
    Sighting s;
    s.id = std::to_string(k + 1);
    s.line = k + 2;
    s.time_utc_ns = c.start_utc_ns + static_cast<std::int64_t>(std::llround(t * 1e9));
    s.encoder = AzElDeg{wrap_0_360_deg(enc.az_deg + nm.encoder_deg * e[2]),
                        enc.el_deg + nm.encoder_deg * e[3]};
    // The INS sample stamped t was taken at t − latency.
    Eigen::Vector3d rate;
    const Attitude logged = track_attitude(c, t - c.latency_s, &rate);
    s.attitude = {wrap_0_360_deg(logged.heading_deg + nm.heading_deg * e[4]),
                  logged.pitch_deg + nm.pitch_deg * e[5], logged.roll_deg + nm.roll_deg * e[6]};
    s.ins_rate_deg_s = rate + c.rate_noise_deg_s * Eigen::Vector3d(g(rng), g(rng), g(rng));
    const double ce = std::max(std::cos(deg_to_rad(target.el_deg)), 1e-9);
    s.target_n = AzElDeg{wrap_0_360_deg(target.az_deg + nm.target_angle_deg * e[7] / ce),
                         target.el_deg + nm.target_angle_deg * e[8]};
    s.target_source = TargetSource::angles;
    out.push_back(std::move(s));
    if (poses) poses->push_back({att, target});
  }
  return out;
}

}  // namespace tcal
