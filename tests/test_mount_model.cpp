#include <gtest/gtest.h>

#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/mount_model.hpp"
#include "test_support.hpp"

using namespace tcal;

namespace {
AzElDeg los_azel(const MountModel& m, double az, double el) {
  return azel_from_direction(m.los_from_encoder({az, el}));
}
MountModel one_term(MountTerm t, double deg) {
  MountModel m;
  m[t] = deg_to_rad(deg);
  return m;
}
}  // namespace

TEST(MountModel, IdealIsEq4) {
  const MountModel m;
  for (double az : {0.0, 45.0, 180.0, 359.0})
    for (double el : {-60.0, 0.0, 30.0, 89.0})
      EXPECT_LT((m.los_from_encoder({az, el}) - direction_from_azel({az, el})).norm(), 1e-15);
}

TEST(MountModel, SmallAngleEffectsOfEachTerm) {
  const double t = 1.0 / 60.0;  // one arcminute
  for (double el : {0.0, 30.0, 60.0}) {
    const double E = deg_to_rad(el);
    const AzElDeg ie = los_azel(one_term(MountTerm::IE, t), 10.0, el);
    EXPECT_NEAR(ie.el_deg - el, t, 1e-9);
    const AzElDeg ca = los_azel(one_term(MountTerm::CA, t), 10.0, el);
    EXPECT_NEAR(azimuth_difference_deg(ca.az_deg, 10.0), t / std::cos(E), 1e-6 * t);
    const AzElDeg np = los_azel(one_term(MountTerm::NPAE, t), 10.0, el);
    EXPECT_NEAR(azimuth_difference_deg(np.az_deg, 10.0), -t * std::tan(E), 1e-6 * t + 1e-12);
    const AzElDeg tf = los_azel(one_term(MountTerm::TF, t), 10.0, el);
    EXPECT_NEAR(tf.el_deg - el, -t * std::cos(E), 1e-6 * t);
  }
}

TEST(MountModel, InverseIsExactWithAllTerms) {
  std::mt19937_64 rng(test::kSeed + 4);
  for (int k = 0; k < 2000; ++k) {
    // TX (∝ cot E) only away from the horizon, where it is defined.
    const AzElDeg enc{test::uniform(rng, 0, 360), test::uniform(rng, -80, 85)};
    const MountModel m = test::random_mount(rng, 0.1, std::abs(enc.el_deg) > 10.0);
    const AzElDeg back = m.encoder_from_los(m.los_from_encoder(enc));
    EXPECT_NEAR(azimuth_difference_deg(back.az_deg, enc.az_deg) * std::cos(deg_to_rad(enc.el_deg)),
                0.0, 1e-9);
    EXPECT_NEAR(back.el_deg, enc.el_deg, 1e-9);
  }
}

TEST(MountModel, TermNames) {
  EXPECT_STREQ(mount_term_name(MountTerm::NPAE), "NPAE");
  EXPECT_TRUE(MountModel{}.is_ideal());
  EXPECT_FALSE(one_term(MountTerm::TF, 0.01).is_ideal());
}
