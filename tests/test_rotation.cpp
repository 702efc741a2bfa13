#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>

#include "tcal/angle.hpp"
#include "tcal/rotation.hpp"
#include "test_support.hpp"

using namespace tcal;

TEST(Rotation, Eq1EqualsProductOfElementaryMatrices) {
  std::mt19937_64 rng(test::kSeed);
  for (int k = 0; k < 1000; ++k) {
    const EulerRad e = test::random_euler(rng, 180.0);
    const Eigen::Matrix3d product =
        frame_rot_y(e.gamma_rad) * frame_rot_x(e.beta_rad) * frame_rot_z(e.alpha_rad);
    EXPECT_LT((euler_to_matrix(e) - product).cwiseAbs().maxCoeff(), 1e-15);
  }
}

TEST(Rotation, ElementaryMatricesArePassiveFrameTurns) {
  // A frame turned by +90° about z sees the old +X axis along its −Y axis.
  const Eigen::Vector3d x(1, 0, 0);
  EXPECT_LT((frame_rot_z(kPi / 2) * x - Eigen::Vector3d(0, -1, 0)).norm(), 1e-15);
  // Turned by +90° about x, the old +Y axis lies along the new −Z.
  EXPECT_LT((frame_rot_x(kPi / 2) * Eigen::Vector3d(0, 1, 0) - Eigen::Vector3d(0, 0, -1)).norm(),
            1e-15);
  // Turned by +90° about y, the old +Z axis lies along the new −X.
  EXPECT_LT((frame_rot_y(kPi / 2) * Eigen::Vector3d(0, 0, 1) - Eigen::Vector3d(-1, 0, 0)).norm(),
            1e-15);
}

TEST(Rotation, Eq3RoundTripIsExact) {
  std::mt19937_64 rng(test::kSeed + 1);
  for (int k = 0; k < 2000; ++k) {
    EulerRad e{test::uniform(rng, -kPi, kPi), test::uniform(rng, -kPi / 2, kPi / 2),
               test::uniform(rng, -kPi, kPi)};
    const EulerRad back = matrix_to_euler(euler_to_matrix(e));
    EXPECT_NEAR(back.alpha_rad, e.alpha_rad, 1e-12);
    EXPECT_NEAR(back.beta_rad, e.beta_rad, 1e-12);
    EXPECT_NEAR(back.gamma_rad, e.gamma_rad, 1e-12);
  }
}

TEST(Rotation, Eq3HandlesGimbalLockWithoutNaN) {
  for (double beta : {kPi / 2, -kPi / 2}) {
    for (double a : {-2.0, 0.0, 0.3, 3.0}) {
      for (double g : {-1.0, 0.0, 0.7}) {
        const Eigen::Matrix3d T = euler_to_matrix({a, beta, g});
        const EulerRad e = matrix_to_euler(T);
        EXPECT_TRUE(std::isfinite(e.alpha_rad) && std::isfinite(e.beta_rad) &&
                    std::isfinite(e.gamma_rad));
        EXPECT_NEAR(e.beta_rad, beta, 1e-7);
        EXPECT_LT((euler_to_matrix(e) - T).cwiseAbs().maxCoeff(), 1e-12);
      }
    }
  }
  // Near, not at, the singularity the round trip still reproduces the matrix.
  const Eigen::Matrix3d T = euler_to_matrix({0.4, kPi / 2 - 1e-9, -0.2});
  EXPECT_LT((euler_to_matrix(matrix_to_euler(T)) - T).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(Rotation, Eq7IsEq1WithMinusHeading) {
  std::mt19937_64 rng(test::kSeed + 2);
  for (int k = 0; k < 500; ++k) {
    const Attitude att = test::random_attitude(rng, 30.0);
    const double H = deg_to_rad(att.heading_deg), P = deg_to_rad(att.pitch_deg),
                 R = deg_to_rad(att.roll_deg);
    // Eq. 7 as printed in the paper (eq. 10's row 3 column 2 is misprinted).
    Eigen::Matrix3d eq7;
    eq7 << std::cos(H) * std::cos(R) + std::sin(H) * std::sin(P) * std::sin(R),
        -std::cos(R) * std::sin(H) + std::cos(H) * std::sin(P) * std::sin(R),
        -std::cos(P) * std::sin(R),  //
        std::cos(P) * std::sin(H), std::cos(H) * std::cos(P), std::sin(P),  //
        std::cos(H) * std::sin(R) - std::cos(R) * std::sin(H) * std::sin(P),
        -std::sin(H) * std::sin(R) - std::cos(H) * std::cos(R) * std::sin(P),
        std::cos(P) * std::cos(R);
    EXPECT_LT((T_n_i_from_attitude(att) - eq7).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_LT((T_n_i_from_attitude(att) - euler_to_matrix({-H, P, R})).cwiseAbs().maxCoeff(),
              1e-15);
  }
}

TEST(Rotation, AttitudeSignsMatchTheSpec) {
  // Heading 90° (nose east): the east direction is straight ahead (+Y of i).
  EXPECT_LT((T_n_i_from_attitude({90, 0, 0}) * Eigen::Vector3d(1, 0, 0) -
             Eigen::Vector3d(0, 1, 0))
                .norm(),
            1e-15);
  // Pitch nose up: the forward axis of i points above the horizon in n.
  const Eigen::Vector3d fwd_n = T_n_i_from_attitude({0, 5, 0}).transpose() * Eigen::Vector3d::UnitY();
  EXPECT_GT(fwd_n.z(), 0.0);
  // Roll right side down: the right axis of i points below the horizon.
  const Eigen::Vector3d right_n =
      T_n_i_from_attitude({0, 0, 5}).transpose() * Eigen::Vector3d::UnitX();
  EXPECT_LT(right_n.z(), 0.0);
}

TEST(Rotation, IsRotationAndAngleBetween) {
  const Eigen::Matrix3d A = euler_to_matrix({0.1, 0.2, 0.3});
  EXPECT_TRUE(is_rotation(A));
  EXPECT_FALSE(is_rotation(-A));
  Eigen::Matrix3d B = A;
  B(0, 0) += 1e-6;
  EXPECT_FALSE(is_rotation(B));
  EXPECT_NEAR(rotation_angle_between(frame_rot_z(1e-9) * A, A), 1e-9, 1e-17);
  EXPECT_NEAR(rotation_angle_between(frame_rot_x(2.5) * A, A), 2.5, 1e-14);
}
