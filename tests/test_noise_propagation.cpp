// The noise model's propagation into the fine calibration's weights, tested
// black-box: campaigns simulated here (a second implementation of SPEC
// section 1, eq. 1, 4, 7, not tcal's simulator), each with one error source
// dominating, must give χ²/dof ≈ 1 under the very noise they were drawn
// with. A σ scaled, a source weighted with another's σ, or the √2 of a
// position-derived target σ (both ends' positions are uncertain) dropped,
// moves χ²/dof by tens of percent; its standard deviation here is
// √(2/dof) ≈ 2 %.
#include <gtest/gtest.h>

#include <Eigen/Core>
#include <GeographicLib/LocalCartesian.hpp>
#include <cmath>
#include <random>
#include <string>
#include <vector>

#include "../src/fine_problem.hpp"
#include "tcal/fine.hpp"
#include "tcal/sightings.hpp"

using namespace tcal;

namespace {

constexpr double kD2R = 3.14159265358979323846 / 180.0;

// Passive elementary turns and eq. 1, written out again on purpose.
Eigen::Matrix3d rz(double a) {
  Eigen::Matrix3d m;
  m << std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1;
  return m;
}
Eigen::Matrix3d rx(double b) {
  Eigen::Matrix3d m;
  m << 1, 0, 0, 0, std::cos(b), std::sin(b), 0, -std::sin(b), std::cos(b);
  return m;
}
Eigen::Matrix3d ry(double g) {
  Eigen::Matrix3d m;
  m << std::cos(g), 0, -std::sin(g), 0, 1, 0, std::sin(g), 0, std::cos(g);
  return m;
}
Eigen::Matrix3d eq1(double a, double b, double g) { return ry(g) * rx(b) * rz(a); }
Eigen::Matrix3d T_n_i(const Attitude& att) {
  return eq1(-att.heading_deg * kD2R, att.pitch_deg * kD2R, att.roll_deg * kD2R);
}
Eigen::Vector3d u(double az_deg, double el_deg) {
  const double A = az_deg * kD2R, E = el_deg * kD2R;
  return {std::cos(E) * std::sin(A), std::cos(E) * std::cos(A), std::sin(E)};
}
AzElDeg azel(const Eigen::Vector3d& v) {
  double az = std::atan2(v.x(), v.y()) / kD2R;
  if (az < 0) az += 360;
  return {az, std::atan2(v.z(), std::hypot(v.x(), v.y())) / kD2R};
}

struct Campaign {
  std::vector<Sighting> sightings;
  std::vector<double> sigma_target_rad;  // √2 σ_pos / r for position rows, else 0
};

/// `n` sightings of targets all round (elevation −2°…12°) from a vehicle
/// turning and tilting, every measurement drawn with the σ of `nm`. With
/// `positions`, each target is given by noisy WGS84 positions of both ends
/// at `range_m`; else by noisy angles.
Campaign simulate(const NoiseModel& nm, bool positions, int n, unsigned seed,
                  double range_m = 1000.0) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  std::uniform_real_distribution<double> U(0.0, 1.0);
  const Eigen::Matrix3d T_i_t = eq1(0.7 * kD2R, -0.4 * kD2R, 0.25 * kD2R);
  const GeographicLib::LocalCartesian site(43.88, 125.35, 220.0);
  Campaign c;
  for (int k = 0; k < n; ++k) {
    const Attitude truth{360.0 * U(rng), -4 + 8 * U(rng), -4 + 8 * U(rng)};
    AzElDeg target{360.0 * U(rng), -2 + 14 * U(rng)};
    Sighting s;
    s.id = std::to_string(k + 1);
    s.line = static_cast<std::size_t>(k + 2);
    if (positions) {
      // True ENU of the target from the site; both ends moved by the noise.
      const Eigen::Vector3d t_enu = range_m * u(target.az_deg, target.el_deg);
      const Eigen::Vector3d dv(g(rng), g(rng), g(rng)), dt(g(rng), g(rng), g(rng));
      const Eigen::Vector3d v_meas = nm.position_m * dv, t_meas = t_enu + nm.position_m * dt;
      GeodeticPosition vp, tp;
      site.Reverse(v_meas.x(), v_meas.y(), v_meas.z(), vp.lat_deg, vp.lon_deg, vp.h_m);
      site.Reverse(t_meas.x(), t_meas.y(), t_meas.z(), tp.lat_deg, tp.lon_deg, tp.h_m);
      // The measured direction, in the measured vehicle's own ENU frame.
      const GeographicLib::LocalCartesian at_vehicle(vp.lat_deg, vp.lon_deg, vp.h_m);
      double x = 0, y = 0, z = 0;
      at_vehicle.Forward(tp.lat_deg, tp.lon_deg, tp.h_m, x, y, z);
      const Eigen::Vector3d d(x, y, z);
      s.vehicle_position = vp;
      s.target_position = tp;
      s.range_m = d.norm();
      s.target_n = azel(d);
      // The true direction in the same frame (the true target seen from the
      // true vehicle, expressed at the measured vehicle: 5 m of 6400 km).
      double tx = 0, ty = 0, tz = 0, lat = 0, lon = 0, h = 0;
      site.Reverse(t_enu.x(), t_enu.y(), t_enu.z(), lat, lon, h);
      double sx = 0, sy = 0, sz = 0;
      at_vehicle.Forward(lat, lon, h, tx, ty, tz);
      at_vehicle.Forward(43.88, 125.35, 220.0, sx, sy, sz);
      target = azel(Eigen::Vector3d(tx - sx, ty - sy, tz - sz));
      c.sigma_target_rad.push_back(std::sqrt(2.0) * nm.position_m / *s.range_m);
    } else {
      const double ce = std::cos(target.el_deg * kD2R);
      s.target_n = AzElDeg{target.az_deg + nm.target_angle_deg * g(rng) / ce,
                           target.el_deg + nm.target_angle_deg * g(rng)};
      c.sigma_target_rad.push_back(0.0);
    }
    // The LOS on the true target, off by the tracker's tangent error.
    Eigen::Vector3d v_t = T_i_t * T_n_i(truth) * u(target.az_deg, target.el_deg);
    const AzElDeg los = azel(v_t);
    const double A = los.az_deg * kD2R, E = los.el_deg * kD2R;
    const Eigen::Vector3d e_az(std::cos(A), -std::sin(A), 0);
    const Eigen::Vector3d e_el(-std::sin(E) * std::sin(A), -std::sin(E) * std::cos(A), std::cos(E));
    const double st = nm.tracking_deg * kD2R;
    v_t = (v_t + st * g(rng) * e_az + st * g(rng) * e_el).normalized();
    const AzElDeg enc = azel(v_t);
    s.encoder = AzElDeg{enc.az_deg + nm.encoder_deg * g(rng), enc.el_deg + nm.encoder_deg * g(rng)};
    s.attitude = {truth.heading_deg + nm.heading_deg * g(rng), truth.pitch_deg + nm.pitch_deg * g(rng),
                  truth.roll_deg + nm.roll_deg * g(rng)};
    c.sightings.push_back(s);
  }
  return c;
}

FineResult fit(const Campaign& c, const NoiseModel& nm) {
  FineOptions o;
  o.noise = nm;
  o.robust = false;  // every sighting is good: nothing may be excluded
  o.estimate_noise = false;  // the figures as given: the test is of their propagation
  o.terms = TermSelection::none;
  return fine_calibrate(c.sightings, o);
}

/// A floor of every source (a tenth of the defaults) under the dominant one,
/// so that no 2×2 residual covariance is singular.
NoiseModel floor_noise() {
  NoiseModel nm;
  nm.heading_deg = 0.002;
  nm.pitch_deg = nm.roll_deg = 0.0005;
  nm.tracking_deg = 0.0003;
  nm.encoder_deg = 0.0001;
  nm.target_angle_deg = 0.0001;
  nm.position_m = 0.1;
  return nm;
}

constexpr int kSightings = 2500;
// 2 × 2500 − 3 dof: χ²/dof has σ = 0.020; 0.08 is 4σ, far below the 0.5–3
// of a source mis-weighted by a factor 2 in σ.
constexpr double kChi2Tol = 0.08;

void expect_chi2_per_dof_one(const NoiseModel& nm, bool positions, unsigned seed) {
  const Campaign c = simulate(nm, positions, kSightings, seed);
  const FineResult r = fit(c, nm);
  ASSERT_EQ(r.used, static_cast<std::size_t>(kSightings));
  const double dof = 2.0 * kSightings - 3;
  ::testing::Test::RecordProperty("chi2_per_dof", std::to_string(r.chi2 / dof));
  EXPECT_NEAR(r.chi2 / dof, 1.0, kChi2Tol) << "χ² " << r.chi2 << " on " << dof << " dof";
}

}  // namespace

TEST(NoisePropagation, PositionTargetSigmaIsSqrt2SigmaPosOverRange) {
  // Only the positions matter: 5 m at both ends of 1 km.
  NoiseModel nm = floor_noise();
  nm.heading_deg = nm.pitch_deg = nm.roll_deg = 0.0;
  nm.tracking_deg = nm.encoder_deg = 1e-6;
  nm.position_m = 5.0;
  const Campaign c = simulate(nm, true, kSightings, 41);
  const FineResult r = fit(c, nm);
  ASSERT_EQ(r.residuals.size(), c.sightings.size());
  // The residuals themselves, in units of √2 σ_pos / r computed here: the
  // fit's three parameters barely absorb 5000 residuals.
  double az2 = 0, el2 = 0;
  for (std::size_t k = 0; k < c.sightings.size(); ++k) {
    const double s = c.sigma_target_rad[k] / kD2R;
    az2 += std::pow(r.residuals[k].az_deg / s, 2);
    el2 += std::pow(r.residuals[k].el_deg / s, 2);
  }
  // Per axis: N = 2500 draws of χ²(1)/N, σ = √(2/N) = 0.028.
  RecordProperty("az_mean_normalized2", std::to_string(az2 / kSightings));
  RecordProperty("el_mean_normalized2", std::to_string(el2 / kSightings));
  RecordProperty("chi2_per_dof", std::to_string(r.chi2 / (2.0 * kSightings - 3)));
  EXPECT_NEAR(az2 / kSightings, 1.0, 0.12);
  EXPECT_NEAR(el2 / kSightings, 1.0, 0.12);
  // And the fit's own weights: Σ normalised² = χ² with 2N − 3 dof.
  const double dof = 2.0 * kSightings - 3;
  EXPECT_NEAR(r.chi2 / dof, 1.0, kChi2Tol) << "χ² " << r.chi2;
  EXPECT_EQ(r.dof, static_cast<int>(dof));
}

TEST(NoisePropagation, PositionTargetSigmaScalesWithRange) {
  // 10 m at 3 km: a different σ_pos / r; only the √2 σ_pos / r law gives 1.
  NoiseModel nm = floor_noise();
  nm.position_m = 10.0;
  const Campaign c = simulate(nm, true, kSightings, 42, 3000.0);
  const FineResult r = fit(c, nm);
  RecordProperty("chi2_per_dof", std::to_string(r.chi2 / (2.0 * kSightings - 3)));
  EXPECT_NEAR(r.chi2 / (2.0 * kSightings - 3), 1.0, kChi2Tol);
}

TEST(NoisePropagation, HeadingDominates) {
  NoiseModel nm = floor_noise();
  nm.heading_deg = 0.03;
  expect_chi2_per_dof_one(nm, false, 43);
}

TEST(NoisePropagation, PitchDominates) {
  NoiseModel nm = floor_noise();
  nm.pitch_deg = 0.01;
  expect_chi2_per_dof_one(nm, false, 44);
}

TEST(NoisePropagation, RollDominates) {
  NoiseModel nm = floor_noise();
  nm.roll_deg = 0.01;
  expect_chi2_per_dof_one(nm, false, 45);
}

TEST(NoisePropagation, TrackerDominates) {
  NoiseModel nm = floor_noise();
  nm.tracking_deg = 0.005;
  expect_chi2_per_dof_one(nm, false, 46);
}

TEST(NoisePropagation, EncodersDominate) {
  NoiseModel nm = floor_noise();
  nm.encoder_deg = 0.005;
  expect_chi2_per_dof_one(nm, false, 47);
}

TEST(NoisePropagation, TargetAnglesDominate) {
  NoiseModel nm = floor_noise();
  nm.target_angle_deg = 0.005;
  expect_chi2_per_dof_one(nm, false, 48);
}

// ---------------------------------------------------------------------------
// White-box: the 2×2 residual covariance of one sighting in closed form, as
// prepare() and FineProblem::set_covariances() compute it (src/fine_problem.cpp): the
// Σ whose inverse weights the sighting, by noise group.
namespace {
Sighting one_sighting(double enc_az, double enc_el) {
  Sighting s;
  s.id = "1";
  s.attitude = {0, 0, 0};
  s.encoder = AzElDeg{enc_az, enc_el};
  s.target_n = AzElDeg{enc_az, enc_el};
  return s;
}
/// Σ of `s`'s residual at the identity calibration, rows (azimuth × cos E,
/// elevation), rad², and the part of it in the INS-attitude group.
Eigen::Matrix2d residual_covariance(const Sighting& s, const NoiseModel& nm,
                                    Eigen::Matrix2d* ins_part = nullptr) {
  using namespace tcal::fine_detail;
  FineProblem prob(prepare({s}, nm), nm);
  prob.set_covariances(Params{});
  const ObsList& obs = prob.sightings();
  if (ins_part) *ins_part = obs[0].Q(kInsGroup);
  return obs[0].Q(kInsGroup) + obs[0].Q(kLosGroup);
}
NoiseModel silent() {
  NoiseModel nm;
  nm.heading_deg = nm.pitch_deg = nm.roll_deg = nm.tracking_deg = nm.encoder_deg = 0;
  nm.target_angle_deg = nm.position_m = 0;
  return nm;
}
}  // namespace

TEST(NoisePropagation, ResidualCovarianceClosedForms) {
  const double E = 20.0, cE = std::cos(E * kD2R);
  Sighting s = one_sighting(70.0, E);
  // Position-derived target: √2 σ_pos / r on each axis.
  {
    Sighting p = s;
    p.range_m = 1000.0;
    NoiseModel nm = silent();
    nm.position_m = 5.0;
    const Eigen::Matrix2d S = residual_covariance(p, nm);
    const double v = std::pow(std::sqrt(2.0) * 5.0 / 1000.0, 2);
    EXPECT_NEAR(S(0, 0), v, 1e-9 * v);
    EXPECT_NEAR(S(1, 1), v, 1e-9 * v);
    EXPECT_NEAR(S(0, 1), 0.0, 1e-9 * v);
  }
  // Tracker: σ² I. Target angles: σ² I.
  for (int which = 0; which < 2; ++which) {
    NoiseModel nm = silent();
    (which ? nm.tracking_deg : nm.target_angle_deg) = 0.003;
    const Eigen::Matrix2d S = residual_covariance(s, nm);
    const double v = std::pow(0.003 * kD2R, 2);
    EXPECT_NEAR(S(0, 0), v, 1e-9 * v);
    EXPECT_NEAR(S(1, 1), v, 1e-9 * v);
  }
  // Encoders: the azimuth encoder moves the LOS by σ cos E on the sky.
  {
    NoiseModel nm = silent();
    nm.encoder_deg = 0.002;
    const Eigen::Matrix2d S = residual_covariance(s, nm);
    const double v = std::pow(0.002 * kD2R, 2);
    EXPECT_NEAR(S(0, 0), v * cE * cE, 1e-9 * v);
    EXPECT_NEAR(S(1, 1), v, 1e-9 * v);
  }
  // Heading at zero attitude: a turn about the vertical, σ_H cos E in azimuth.
  {
    NoiseModel nm = silent();
    nm.heading_deg = 0.02;
    Eigen::Matrix2d ins;
    const Eigen::Matrix2d S = residual_covariance(s, nm, &ins);
    const double v = std::pow(0.02 * kD2R, 2);
    EXPECT_NEAR(S(0, 0), v * cE * cE, 1e-9 * v);
    EXPECT_NEAR(S(1, 1), 0.0, 1e-9 * v);
    EXPECT_NEAR((S - ins).norm(), 0.0, 1e-12 * v);  // all of it the INS group's
  }
  // Pitch at azimuth 70° relative to the vehicle: a tilt about the
  // vehicle's right axis moves the LOS up by σ_P cos 70° and sideways by
  // σ_P sin 70° sin E; roll the other way round.
  {
    NoiseModel nm = silent();
    nm.pitch_deg = 0.01;
    const Eigen::Matrix2d S = residual_covariance(s, nm);
    const double v = std::pow(0.01 * kD2R, 2);
    const double sA = std::sin(70.0 * kD2R), cA = std::cos(70.0 * kD2R), sE = std::sin(E * kD2R);
    EXPECT_NEAR(S(1, 1), v * cA * cA, 1e-9 * v);
    EXPECT_NEAR(S(0, 0), v * sA * sA * sE * sE, 1e-9 * v);
  }
}
