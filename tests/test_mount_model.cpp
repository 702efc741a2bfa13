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

TEST(MountModel, SmallAngleEffectsOfTxAndHarmonics) {
  // Closed forms written out here, independently of the term table: the
  // true LOS minus the encoder reading, for a term of one arcminute.
  const double t = 1.0 / 60.0;
  struct Effect {
    MountTerm term;
    double (*d_az)(double A, double E);  // ΔA on the sky is ΔA · cos E
    double (*d_el)(double A, double E);
  };
  auto zero = [](double, double) { return 0.0; };
  const Effect effects[] = {
      {MountTerm::TX, zero, [](double, double E) { return -std::cos(E) / std::sin(E); }},
      {MountTerm::HASA, [](double A, double) { return std::sin(A); }, zero},
      {MountTerm::HACA, [](double A, double) { return std::cos(A); }, zero},
      {MountTerm::HASA2, [](double A, double) { return std::sin(2 * A); }, zero},
      {MountTerm::HACA2, [](double A, double) { return std::cos(2 * A); }, zero},
      {MountTerm::HASA3, [](double A, double) { return std::sin(3 * A); }, zero},
      {MountTerm::HACA3, [](double A, double) { return std::cos(3 * A); }, zero},
      {MountTerm::HZSA, zero, [](double A, double) { return -std::sin(A); }},
      {MountTerm::HZCA, zero, [](double A, double) { return -std::cos(A); }},
      {MountTerm::HZSA2, zero, [](double A, double) { return -std::sin(2 * A); }},
      {MountTerm::HZCA2, zero, [](double A, double) { return -std::cos(2 * A); }},
      {MountTerm::HESE, zero, [](double, double E) { return std::sin(E); }},
      {MountTerm::HESE2, zero, [](double, double E) { return std::sin(2 * E); }},
      {MountTerm::HECE2, zero, [](double, double E) { return std::cos(2 * E); }},
  };
  for (const Effect& f : effects)
    for (double az : {10.0, 100.0, 200.0, 300.0})
      for (double el : {15.0, 40.0, 70.0}) {
        const double A = deg_to_rad(az), E = deg_to_rad(el);
        const AzElDeg los = los_azel(one_term(f.term, t), az, el);
        EXPECT_NEAR(azimuth_difference_deg(los.az_deg, az), t * f.d_az(A, E), 1e-6 * t)
            << mount_term_name(f.term) << " az " << az << " el " << el;
        EXPECT_NEAR(los.el_deg - el, t * f.d_el(A, E), 1e-6 * t)
            << mount_term_name(f.term) << " az " << az << " el " << el;
      }
}

TEST(MountModel, NamesRoundTripAndTheTableIsInEnumOrder) {
  for (int k = 0; k < kMountTermCount; ++k) {
    EXPECT_EQ(static_cast<int>(kMountTermTable[k].id), k);
    EXPECT_EQ(mount_term_from_name(kMountTermTable[k].name), kMountTermTable[k].id);
  }
  EXPECT_FALSE(mount_term_from_name("HECE").has_value());  // TPOINT's HECE is −TF
  EXPECT_FALSE(mount_term_from_name("ie").has_value());
}
