#include <gtest/gtest.h>

#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/coarse.hpp"
#include "tcal/error.hpp"
#include "tcal/pointing.hpp"
#include "test_support.hpp"

using namespace tcal;

namespace {
constexpr double kArcsec = 1.0 / 3600.0;

struct Truth {
  Eigen::Matrix3d T_i_t;
  Attitude ins;
  MountModel mount;
  double encoder_el_deg;
};

Truth random_truth(std::mt19937_64& rng, double tilt_deg) {
  Truth t;
  t.T_i_t = euler_to_matrix(test::random_euler(rng, 0.4));
  t.ins = {test::uniform(rng, 0, 360), test::uniform(rng, -tilt_deg, tilt_deg),
           test::uniform(rng, -tilt_deg, tilt_deg)};
  t.mount[MountTerm::IE] = deg_to_rad(test::uniform(rng, -0.3, 0.3));
  t.encoder_el_deg = test::uniform(rng, -0.1, 0.1);
  return t;
}

/// Exact P_t, R_t of the turntable: eq. 3 of T_n_t = T(−H_t, P_t, R_t).
EulerRad turntable_attitude(const Truth& t) {
  return matrix_to_euler(t.T_i_t * T_n_i_from_attitude(t.ins));
}
}  // namespace

TEST(Coarse, RecoversOffsetsExactlyFromExactReadings) {
  std::mt19937_64 rng(test::kSeed + 8);
  for (int k = 0; k < 500; ++k) {
    const Truth t = random_truth(rng, 0.5);
    const Eigen::Matrix3d T_n_t = t.T_i_t * T_n_i_from_attitude(t.ins);
    const LevelReadings lr = simulate_level_readings(T_n_t, t.mount, t.encoder_el_deg);
    const CoarseResult r = coarse_calibrate({lr, t.ins.pitch_deg, t.ins.roll_deg, t.encoder_el_deg});
    const EulerRad e = turntable_attitude(t);
    EXPECT_NEAR(r.pitch_t_deg, rad_to_deg(e.beta_rad), 1e-9 * kArcsec);
    EXPECT_NEAR(r.roll_t_deg, rad_to_deg(e.gamma_rad), 1e-9 * kArcsec);
    EXPECT_NEAR(r.delta_pitch_deg, rad_to_deg(e.beta_rad) - t.ins.pitch_deg, 1e-9 * kArcsec);
    EXPECT_NEAR(r.delta_roll_deg, rad_to_deg(e.gamma_rad) - t.ins.roll_deg, 1e-9 * kArcsec);
    EXPECT_NEAR(r.elevation_index_deg, rad_to_deg(t.mount[MountTerm::IE]), 1e-9 * kArcsec);
    EXPECT_LE(r.status.iterations, 10);
    EXPECT_TRUE(r.status.converged());
  }
}

TEST(Coarse, SmallAngleFormsAgreeWithin1ArcsecOverTheLevelRange) {
  // Worst corners of the level's ±1.15° range: all readings at the ends.
  const ElectronicLevel level;
  const double m = level.range_deg();
  double worst = 0.0;
  for (double a : {-m, -m / 2, 0.0, m / 2, m})
    for (double a2 : {-m, -m / 2, 0.0, m / 2, m})
      for (double r : {-m, 0.0, m}) {
        const CoarseResult c = coarse_calibrate({{a, a2, r}, 0, 0, 0});
        worst = std::max({worst, std::abs(c.alpha0_deg - c.alpha0_small_deg),
                          std::abs(c.pitch_t_deg - c.pitch_t_small_deg),
                          std::abs(c.roll_t_deg - c.roll_t_small_deg)});
      }
  EXPECT_LT(worst, 1.0 * kArcsec);
  EXPECT_GT(worst, 0.001 * kArcsec);  // the exact relations do differ
}

TEST(Coarse, QuantisedReadingsRecoverWithinTheLevelResolution) {
  const ElectronicLevel level;
  const double q = level.resolution_deg();
  EXPECT_NEAR(q * 3600, 2.06, 0.01);
  EXPECT_NEAR(level.range_deg(), 1.1458, 0.001);
  std::mt19937_64 rng(test::kSeed + 9);
  for (int k = 0; k < 500; ++k) {
    const Truth t = random_truth(rng, 0.4);
    const Eigen::Matrix3d T_n_t = t.T_i_t * T_n_i_from_attitude(t.ins);
    const LevelReadings exact = simulate_level_readings(T_n_t, t.mount, t.encoder_el_deg);
    auto quant = [&](double deg) {
      return level.to_deg(level.to_digits(deg), LevelUnit::digits, "reading");
    };
    const LevelReadings lr{quant(exact.az0_deg), quant(exact.az180_deg), quant(exact.az90_deg)};
    const CoarseResult r = coarse_calibrate({lr, t.ins.pitch_deg, t.ins.roll_deg, t.encoder_el_deg});
    const EulerRad e = turntable_attitude(t);
    EXPECT_LE(std::abs(r.pitch_t_deg - rad_to_deg(e.beta_rad)), q / 2 * 1.001);
    EXPECT_LE(std::abs(r.roll_t_deg - rad_to_deg(e.gamma_rad)), q * 1.001);
    EXPECT_LE(std::abs(r.elevation_index_deg - rad_to_deg(t.mount[MountTerm::IE])), q / 2 * 1.001);
  }
}

TEST(Coarse, LevelUnitsAndRange) {
  const ElectronicLevel level;
  EXPECT_NEAR(level.to_deg(1.0, LevelUnit::digits, "r") * 3600, 2.0626, 1e-3);
  EXPECT_DOUBLE_EQ(level.to_deg(36.0, LevelUnit::arcsec, "r"), 0.01);
  EXPECT_DOUBLE_EQ(level.to_deg(2000.0, LevelUnit::digits, "r"), level.range_deg());
  EXPECT_THROW(level.to_deg(2000.5, LevelUnit::digits, "r"), InputError);
  EXPECT_THROW(level.to_deg(1.2, LevelUnit::deg, "r"), InputError);
  EXPECT_THROW(level.to_deg(NAN, LevelUnit::deg, "r"), InputError);
  EXPECT_THROW(parse_level_unit("mrad"), InputError);
}

TEST(Coarse, PaperFieldExampleInKind) {
  // Paper section 6: after the indoor session the display of a target at
  // (239.712°, −0.118°) was off by (−1.088°, 0.028°): elevation nearly right,
  // azimuth off by the heading offset the level cannot see. Reproduce it with
  // a mounting whose heading offset shows as −1.088° and small tilts (α of eq. 1
  // turns the turntable frame anticlockwise, so it is −1.088° here).
  Truth t;
  t.T_i_t = euler_to_matrix({deg_to_rad(-1.088), deg_to_rad(0.186), deg_to_rad(-0.051)});
  t.ins = {12.0, 0.3, -0.2};
  t.encoder_el_deg = 0.0;
  const Eigen::Matrix3d T_n_t = t.T_i_t * T_n_i_from_attitude(t.ins);
  const ElectronicLevel level;
  auto quant = [&](double d) { return level.to_deg(level.to_digits(d), LevelUnit::digits, "r"); };
  const LevelReadings ex = simulate_level_readings(T_n_t, t.mount, 0.0);
  const CoarseResult r = coarse_calibrate(
      {{quant(ex.az0_deg), quant(ex.az180_deg), quant(ex.az90_deg)}, t.ins.pitch_deg,
       t.ins.roll_deg, 0.0});
  const Calibration coarse = coarse_calibration(r);
  Calibration truth;
  truth.T_i_t = t.T_i_t;
  // In the field: vehicle at another attitude, LOS centred on the target.
  const Attitude field{200.0, 1.2, -0.8};
  const AzElDeg target{239.712, -0.118};
  const AzElDeg encoder = guide(truth, field, target);
  const PointingError err = pointing_error(display(coarse, field, encoder), target);
  EXPECT_NEAR(err.az_deg, -1.088, 0.01);  // the uncalibrated heading offset
  EXPECT_LT(std::abs(err.el_deg), 0.03);  // elevation close: 0.028° in the paper
}
