#pragma once
/// @file spring_forces.hpp
/// @brief Energy, force and stiffness of springs: per spring (pure kernels on d) and assembled.
///
/// Energy of one spring: E(d) = 1/2 k (|d| - L)^2, d = sum_k w_k x_k + b.
///   gradient  dE/dd = k (|d| - L) d/|d|
///   Hessian   d2E/dd2 = k [ I - (L/|d|) (I - u u^T) ],   u = d/|d|
/// The Hessian is indefinite when the spring is compressed (|d| < L): its transverse part is
/// negative. Implicit solvers use the projection that clamps (1 - L/|d|) at zero, which keeps
/// Newton's systems positive definite (Choi & Ko 2002; Teran et al. 2005 for the idea).
/// Force on point p_k: f_k = -w_k dE/dd; stiffness block (a, b): w_a w_b d2E/dd2.
/// A clustered spring (spring_model.hpp) has E = 1/2 k |d - R d0|^2 with its cluster's best
/// rotation R: gradient k (d - R d0), Hessian k I plus the coupling from R's change
/// (cluster_rotation.hpp), which `project` drops.

#include <Eigen/Sparse>

#include "medspring/model/spring_model.hpp"

namespace medspring {

/// @brief Energy of one spring with vector d.
double spring_energy(const Vec3& d, double rest, double k);
/// @brief dE/dd of one spring.
Vec3 spring_gradient(const Vec3& d, double rest, double k);
/// @brief d2E/dd2 of one spring; `project` clamps its negative transverse part.
Mat3 spring_hessian(const Vec3& d, double rest, double k, bool project);

/// @brief Total elastic energy (J) at positions x (3n): springs and the volume term.
double elastic_energy(const SpringModel& model, const Eigen::VectorXd& x);
/// @brief Adds the elastic forces -dE/dx at x to f (3n): springs and the volume term.
void add_elastic_forces(const SpringModel& model, const Eigen::VectorXd& x, Eigen::VectorXd& f);
/// @brief Adds spring and point damper forces at (x, v) to f.
void add_damping_forces(const SpringModel& model, const Eigen::VectorXd& x,
                        const Eigen::VectorXd& v, Eigen::VectorXd& f);
/// @brief Hessian of the elastic energy, 3n x 3n (`project`: clamp each spring's indefinite part
/// and drop the clusters' rotation coupling, and the volume term's pressure part), less the volume
/// term's rank-one part (volume_rank_one). `with_cluster_coupling` false leaves the clusters'
/// coupling out of the exact Hessian too, for a solver that takes it as cluster_coupling's
/// low-rank sum (as a matrix it fills each cluster's block of points densely).
Eigen::SparseMatrix<double> stiffness_matrix(const SpringModel& model, const Eigen::VectorXd& x,
                                             bool project, bool with_cluster_coupling = true);
/// @brief The clusters' rotation coupling of the exact Hessian as Q diag(coef) Q^T, three columns
/// per cluster: with F = sum k d d0^T and RotationCurvature's U, V and pairs (i, j), column (f, p)
/// is sum over f's springs t of k_t A_t^T (u_i (d0_t . v_j) - u_j (d0_t . v_i)), A_t the map from
/// x to d_t, and coef = -weight (a cluster that turns relieves its springs). Returns Q (3n x 3
/// clusters; no columns for a model without clusters).
Eigen::SparseMatrix<double> cluster_coupling(const SpringModel& model, const Eigen::VectorXd& x,
                                             Eigen::VectorXd& coef);
/// @brief Volume the surface faces enclose at x (m^3; faces wound outward).
double enclosed_volume(const SpringModel& model, const Eigen::VectorXd& x);
/// @brief The volume term's energy at x (0 for a model without one).
double volume_energy(const SpringModel& model, const Eigen::VectorXd& x);
/// @brief Adds the volume term's forces -dE/dx at x to f (3n): the pressure -K (V - V0) / V0
/// on dV/dx.
void add_volume_forces(const SpringModel& model, const Eigen::VectorXd& x, Eigen::VectorXd& f);
/// @brief The volume term's dense part of the Hessian, coef u u^T with u = dV/dx (3n), which
/// stiffness_matrix leaves out (it would couple every pair of surface points); returns coef
/// (K / V0), 0 for a model without a volume term; `volume`, if given, gets V at x (for a model
/// with the term).
double volume_rank_one(const SpringModel& model, const Eigen::VectorXd& x, Eigen::VectorXd& u,
                       double* volume = nullptr);
/// @brief Damping matrix D at x, with damper forces f = -D v (spring dampers and point dampers).
Eigen::SparseMatrix<double> damping_matrix(const SpringModel& model, const Eigen::VectorXd& x);
/// @brief Kinetic energy 1/2 v^T M v.
double kinetic_energy(const SpringModel& model, const Eigen::VectorXd& v);

}  // namespace medspring
