#pragma once
/// @file statics.hpp
/// @brief Static equilibrium by Newton's method with a line search, for any elastic energy
/// over point positions: the finite-element reference and the spring models go through the
/// same solver with the same loads, so they are compared on equal terms.
///
/// Minimises  Pi(x) = E(x) - f^T x + contact(x)  over the free coordinates, the fixed ones held
/// at their targets. Each Newton step solves with the projected (positive semidefinite) Hessian
/// by CHOLMOD's supernodal Cholesky, then backtracks until Pi decreases enough (Armijo); an
/// inadmissible state (an inverted element) has infinite energy, so the search steps back from
/// it. Loads are applied in increments, each solved to equilibrium from the last.
/// A rigid sphere (a probe) is a penalty on the points inside it: 1/2 k_c (r - |x - c|)^2.

#include <Eigen/Sparse>
#include <string>
#include <vector>

#include "core/types.hpp"
#include "model/spring_model.hpp"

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
};

/// @brief A spring model's elastic energy (spring_forces.hpp): springs, spokes and, if the
/// model has them, return springs to anchors.
class SpringEnergy final : public StaticEnergy {
 public:
  explicit SpringEnergy(const SpringModel& model) : m_model(model) {}
  int num_points() const override { return m_model.num_points(); }
  double energy(const Eigen::VectorXd& x) const override;
  void gradient(const Eigen::VectorXd& x, Eigen::VectorXd& g) const override;
  Eigen::SparseMatrix<double> hessian(const Eigen::VectorXd& x, bool project) const override;

 private:
  const SpringModel& m_model;
};

/// @brief A rigid sphere that points may not enter, moving from `start` to `center` over the
/// load increments.
struct StaticSphere {
  Vec3 start = Vec3::Zero(), center = Vec3::Zero();
  double radius = 0;
};

/// @brief Loads and constraints; each increment applies the fraction s of each, s = 1/N .. 1.
struct StaticLoads {
  Eigen::VectorXd force;           ///< 3n external forces (N) at s = 1; empty: none
  std::vector<int> fixed;          ///< points held: at s they sit at start + s (target - start)
  std::vector<Vec3> targets;       ///< their final positions
  std::vector<int> fixed_coords;   ///< single coordinates held where they start (3 i + axis): rollers
  std::vector<StaticSphere> spheres;
  std::vector<int> contact_points; ///< points the spheres act on
};

struct StaticOptions {
  int load_steps = 4;
  int max_iterations = 60;       ///< Newton iterations per increment
  double tolerance = 1e-7;       ///< |free gradient| / force scale (applied, reactions, contact)
  double contact_stiffness = 0;  ///< N/m per point; <= 0: 1e3 times the points' mean stiffness
};

struct StaticResult {
  Eigen::VectorXd x;
  bool converged = false;
  int iterations = 0;               ///< Newton iterations, all increments
  double residual = 0;              ///< relative, at the end
  std::vector<Vec3> reactions;      ///< per held point: the force of the body on what holds it (N)
  Vec3 contact_force = Vec3::Zero();///< force of the body on the spheres (N)
  double max_penetration = 0;       ///< deepest point inside a sphere (m)
};

/// @brief Equilibrium of `energy` under `loads`, from positions x0 (targets and spheres start
/// from x0's state).
/// @throws InputError(name, ...) for loads that do not fit the energy's points, or when the
/// body is not held (the Hessian is singular: it could move freely)
StaticResult solve_static(const StaticEnergy& energy, const StaticLoads& loads, const Eigen::VectorXd& x0,
                          const StaticOptions& options, const std::string& name);

}  // namespace medspring
