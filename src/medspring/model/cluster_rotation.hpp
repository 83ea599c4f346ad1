#pragma once
/// @file cluster_rotation.hpp
/// @brief The rotation of a spring cluster: shape matching over the cluster's springs.
///
/// A cluster's springs s have vectors d_s now and d0_s at rest. Their energy
///     E = sum_s 1/2 k_s |d_s - R d0_s|^2
/// is least for the proper rotation R that maximises tr(R^T F), F = sum_s k_s d_s d0_s^T: the
/// rotation of F's polar decomposition, with the smallest singular direction flipped when F
/// would need a reflection. Because R minimises E, dE/dx at the best R is the fixed-R gradient
/// (the envelope theorem); the Hessian adds the term from R's own change (cluster_hessian).

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

#include "medspring/model/spring_model.hpp"

namespace medspring {

/// @brief The proper rotation maximising tr(R^T F) (identity for F = 0).
Mat3 best_rotation(const Mat3& F);

/// @brief Refines `q` toward best_rotation(F) by at most `iterations` Newton steps on the
/// rotation: cheap when q is already close, as between solver iterations. True once a step
/// turned it by less than 1e-8 rad (converged to rounding); false if the steps ran out first.
bool refine_rotation(const Mat3& F, Eigen::Quaterniond& q, int iterations);

/// @brief F_f = sum k_s d_s d0_s^T over each cluster's springs at positions x.
std::vector<Mat3> cluster_matrices(const SpringModel& model, const Eigen::VectorXd& x);

/// @brief best_rotation of each cluster at positions x.
std::vector<Mat3> cluster_rotations(const SpringModel& model, const Eigen::VectorXd& x);

/// @brief The curvature of phi(F) = max_R tr(R^T F), the term a cluster's rotation adds to its
/// springs' Hessian: with F = U diag(sigma) V^T (signed, as best_rotation takes it),
///   d2 phi[dF, dF] = sum over the pairs (i, j) of (u_i^T dF v_j - u_j^T dF v_i)^2 / (sigma_i +
///   sigma_j),
/// so three rank-one terms. Pair p is (i, j) = (0, 1), (0, 2), (1, 2): `weight[p]` is
/// 1 / (sigma_i + sigma_j), 0 where that sum vanishes (F degenerate).
struct RotationCurvature {
  Mat3 U = Mat3::Identity(), V = Mat3::Identity();
  Vec3 weight = Vec3::Zero();
  static constexpr int kPairs[3][2] = {{0, 1}, {0, 2}, {1, 2}};
};
RotationCurvature rotation_curvature(const Mat3& F);

}  // namespace medspring
