#pragma once
/// @file statics.hpp
/// @brief Static equilibrium by Newton's method with a line search, for any elastic energy
/// over point positions: the finite-element reference and the spring models go through the
/// same solver with the same loads, so they are compared on equal terms.
///
/// Minimises  Pi(x) = E(x) - f^T x + contact(x)  over the free coordinates, the fixed ones held
/// at their targets. Each Newton step solves with the exact Hessian where it is positive
/// definite, else the projected one, by CHOLMOD's supernodal Cholesky, then backtracks until Pi
/// decreases enough (Armijo); an inadmissible state (an inverted element) has infinite energy,
/// so the search steps back from it. Where steps keep failing (past a buckling point), a
/// Levenberg-Marquardt damping takes the solve downhill to a stable state. Loads are applied
/// in increments, each solved from the last, halved (a few times at most) where one fails.
/// A rigid sphere (a probe) is a penalty on the points inside it, about 1/2 k_c (r - |x - c|)^2
/// (smoothed over the first 2% of its radius); a surface may be kept from passing through
/// itself by the penalty of self_contact.hpp, with the same k_c.

#include <Eigen/Sparse>
#include <string>
#include <vector>

#include "medspring/core/types.hpp"
#include "medspring/fem/self_contact.hpp"
#include "medspring/model/spring_model.hpp"

namespace medspring {

/// @brief An elastic energy over n points (3n stacked coordinates).
class StaticEnergy {
 public:
  virtual ~StaticEnergy() = default;
  virtual int num_points() const = 0;
  /// @brief Energy (J) at x; +infinity where x is inadmissible.
  virtual double energy(const Eigen::VectorXd& x) const = 0;
  /// @brief g = dE/dx (3n).
  virtual void gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const = 0;
  /// @brief The Hessian (3n x 3n, lower and upper); `project`: made positive semidefinite.
  virtual Eigen::SparseMatrix<double> hessian(const Eigen::VectorXd& x, bool project) const = 0;
  /// @brief Low-rank parts of the Hessian that hessian() leaves out because they would fill the
  /// sparse factor: Q diag(coef) Q^T over the returned Q's columns (3n x r); `project` keeps
  /// only those that are positive semidefinite (coef > 0). The solver adds them by Woodbury's
  /// identity. None by default.
  virtual Eigen::SparseMatrix<double> low_rank(const Eigen::VectorXd& x, bool /*project*/,
                                               Eigen::VectorXd& coef) const {
    coef.resize(0);
    return Eigen::SparseMatrix<double>(x.size(), 0);
  }
};

/// @brief A spring model's elastic energy (spring_forces.hpp): springs, spokes and, if the
/// model has them, return springs to anchors. The volume term's rank-one part and the clusters'
/// rotation coupling (three terms a cluster) are its low-rank part.
class SpringEnergy final : public StaticEnergy {
 public:
  explicit SpringEnergy(const SpringModel& model) : m_model(model) {}
  int num_points() const override { return m_model.num_points(); }
  double energy(const Eigen::VectorXd& x) const override;
  void gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const override;
  Eigen::SparseMatrix<double> hessian(const Eigen::VectorXd& x, bool project) const override;
  Eigen::SparseMatrix<double> low_rank(const Eigen::VectorXd& x, bool project,
                                       Eigen::VectorXd& coef) const override;

 private:
  const SpringModel& m_model;
};

/// @brief Another energy plus zero-length springs from some of its points to fixed anchors
/// (an elastic foundation: the surroundings a spring model's return springs stand for).
class AnchoredEnergy final : public StaticEnergy {
 public:
  AnchoredEnergy(const StaticEnergy& inner, std::vector<int> points, std::vector<double> stiffness,
                 std::vector<Vec3> anchors)
      : m_inner(inner),
        m_points(std::move(points)),
        m_k(std::move(stiffness)),
        m_anchors(std::move(anchors)) {}
  int num_points() const override { return m_inner.num_points(); }
  double energy(const Eigen::VectorXd& x) const override;
  void gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const override;
  Eigen::SparseMatrix<double> hessian(const Eigen::VectorXd& x, bool project) const override;
  Eigen::SparseMatrix<double> low_rank(const Eigen::VectorXd& x, bool project,
                                       Eigen::VectorXd& coef) const override {
    return m_inner.low_rank(x, project, coef);
  }

 private:
  const StaticEnergy& m_inner;
  std::vector<int> m_points;
  std::vector<double> m_k;
  std::vector<Vec3> m_anchors;
};

/// @brief A rigid sphere that points may not enter, moving from `start` to `center` over the
/// load increments.
struct StaticSphere {
  Vec3 start = Vec3::Zero(), center = Vec3::Zero();
  double radius = 0;
};

/// @brief Loads and constraints; each increment applies the fraction s of each, s = 1/N .. 1.
struct StaticLoads {
  Eigen::VectorXd force;  ///< 3n external forces (N) at s = 1; empty: none
  Eigen::VectorXd
      force_start;         ///< the forces at s = 0 (continuing from an earlier load); empty: none
  std::vector<int> fixed;  ///< points held: at s they sit at start + s (target - start)
  std::vector<Vec3> targets;  ///< their final positions
  std::vector<int>
      fixed_coords;  ///< single coordinates held where they start (3 i + axis): rollers
  std::vector<StaticSphere> spheres;
  std::vector<int> contact_points;  ///< points the spheres act on
  std::vector<Face> contact_faces;  ///< and surface triangles, sampled a quarter of an edge apart
  SelfContactSurface self_contact;  ///< a surface that may not pass through itself (none: empty)
};

struct StaticOptions {
  int load_steps = 4;
  int max_iterations = 100;        ///< Newton iterations per increment
  int max_total_iterations = 500;  ///< in all: past it the solve stops, unconverged, where it is
  double tolerance = 1e-6;         ///< |free gradient| / force scale (applied, reactions, contact)
  double contact_stiffness = 0;    ///< N/m per point; <= 0: 100 times the points' mean stiffness
  bool warn =
      true;  ///< log a warning where the solve stops unconverged (false: the caller has a fallback)
};

struct StaticResult {
  Eigen::VectorXd x;
  bool converged = false;
  int iterations = 0;           ///< Newton iterations, all increments
  double residual = 0;          ///< relative, at the end
  std::vector<Vec3> reactions;  ///< per held point: the force of the body on what holds it (N)
  Vec3 contact_force = Vec3::Zero();  ///< force of the body on the spheres (N)
  double max_penetration = 0;         ///< deepest point inside a sphere (m)
  int self_contacts = 0;  ///< pairs of the self-contact surface pressed together at the end
};

/// @brief Equilibrium of `energy` under `loads`, from positions x0 (targets and spheres start
/// from x0's state).
/// @throws InputError(name, ...) for loads that do not fit the energy's points, or when the
/// body is not held (the Hessian is singular: it could move freely)
StaticResult solve_static(const StaticEnergy& energy, const StaticLoads& loads,
                          const Eigen::VectorXd& x0, const StaticOptions& options,
                          const std::string& name);

}  // namespace medspring
