#pragma once
/// @file wahba.hpp
/// The weighted least-squares rotation between two sets of directions
/// (Wahba's problem), solved by SVD (Markley 1988).
///
/// Conventions: finds the passive `R = T_a_b` with `b_k ≈ R a_k`, a proper
/// rotation (det +1) even for noisy or planar data.

#include <Eigen/Core>
#include <span>

namespace tcal {

/// R minimising Σ w_k |b_k − R a_k|²: with B = Σ w_k b_k a_kᵀ = U S Vᵀ,
/// R = U diag(1, 1, det U det V) Vᵀ. Exact (rounding only) when the data
/// fit a rotation; needs two non-parallel directions. Returns std::nullopt-
/// like identity with `ok == false` when B has rank < 2.
struct WahbaSolution {
  Eigen::Matrix3d R = Eigen::Matrix3d::Identity();
  bool ok = false;
  /// Singular values of B, descending; s[1]/s[0] measures how far the data
  /// are from one direction.
  Eigen::Vector3d singular_values = Eigen::Vector3d::Zero();
};
WahbaSolution wahba_svd(std::span<const Eigen::Vector3d> a, std::span<const Eigen::Vector3d> b,
                        std::span<const double> w);

/// The rotation nearest (Frobenius) to a 3×3 matrix: its polar factor.
Eigen::Matrix3d nearest_rotation(const Eigen::Matrix3d& M);

}  // namespace tcal
