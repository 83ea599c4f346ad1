#pragma once
/// @file solver.hpp
/// @brief Time integrators for a SpringModel at a fixed step.
///
/// All three advance backward or forward Euler's equation of motion
///     M dv/dt = f_el(x) - D v + f_ext,   dx/dt = v,
/// for the model's springs (f_el), dampers (D) and the interactions' loads (f_ext and points
/// whose positions are prescribed, like a forceps grasp).
///   - SymplecticEuler: v += dt M^-1 f(x, v); x += dt v. Cheapest; stable only below
///     stable_step_bound().
///   - ImplicitEuler: minimises backward Euler's incremental potential
///       Phi(z) = |z - x - dt v|^2_M / (2 dt^2) + |z - x|^2_D / (2 dt) + E(z) - f_ext . z
///     by Newton's method with conjugate gradients (matrix-free) and a backtracking line search.
///     The spring Hessians are projected to be positive semi-definite, so every Newton system is
///     positive definite and the step is unconditionally stable.
///   - Projective: the same Phi by local/global iterations (Liu, Bargteil, O'Brien, Kavan 2013,
///     "Fast Simulation of Mass-Spring Systems"; Bouaziz et al. 2014): each spring projects its
///     d onto the sphere of its rest length, then one sparse solve with a Cholesky factor
///     computed once (per step size and set of fixed points) and reused every iteration.
///     Each step starts from x + dt v + dt^2 a, the last step's motion carried on
///     (SimState::acceleration). Zero-length and midpoint springs are the same kind of
///     constraint. Dampers act on the whole relative velocity here (DamperMode::AlongSpring
///     and Isotropic), which keeps the matrix constant and the sweep cheapest; with
///     DamperMode::AlongSpringEverywhere they act along each spring, frozen along its
///     direction at the step's start: the matrix keeps the isotropic damper and every
///     iteration gives back its part across the spring.
///     GlobalStep::Chebyshev replaces the factor by one Jacobi sweep per iteration, accelerated
///     by Chebyshev's semi-iterative method (Wang 2015, "A Chebyshev Semi-Iterative Approach for
///     Accelerating Projective and Position-based Dynamics"): each iteration then costs one pass
///     over the springs and one over the matrix, so the cost grows linearly with the mesh.

#include <Eigen/Core>
#include <memory>
#include <string>
#include <vector>

#include "medspring/model/spring_model.hpp"

namespace medspring {

/// @brief Positions and velocities (3n each, m and m/s) and the time (s).
struct SimState {
  Eigen::VectorXd x;
  Eigen::VectorXd v;
  double time = 0;
  /// The last projective step's change of velocity over its dt (3n, m/s^2; empty: none yet).
  /// The projective solver starts its next step from x + dt v + dt^2 a, the motion carried
  /// on, which is closer to the step's answer than x + dt v when the organ moves smoothly, so
  /// fewer iterations reach a tolerance. Only the first guess: the answer is the same.
  Eigen::VectorXd acceleration;
  /// The step before's acceleration (3n; empty: none yet). Where the acceleration changes
  /// smoothly (a hand's press), the first guess carries that change on too, with 2a - this in
  /// place of a.
  Eigen::VectorXd earlier_acceleration;
  /// The clusters' rotations at the end of the last projective step (4 per cluster: a quaternion's
  /// w, x, y, z; empty: none yet). The next step fits its clusters' rotations by Newton steps
  /// from these, instead of afresh.
  Eigen::VectorXd cluster_rotations;
};

/// @brief A state at rest: x at the rest positions, v zero.
SimState rest_state(const SpringModel& model);

/// @brief What interactions impose on one step.
struct StepLoads {
  Eigen::VectorXd force;      ///< 3n external forces (N), gravity included; empty means none
  std::vector<int> fixed;     ///< points whose end-of-step positions are prescribed, ascending
  std::vector<Vec3> targets;  ///< their positions at the end of the step (m)
};

/// @brief The integrators.
enum class SolverKind { SymplecticEuler, ImplicitEuler, Projective };

/// @brief Parses "symplectic", "implicit" or "projective" (also "fast", "pd").
/// @throws InputError naming `flag` otherwise
SolverKind parse_solver(const std::string& name, const std::string& flag = "--solver");
/// @brief The solver's name as parse_solver() reads it.
const char* solver_name(SolverKind kind);

/// @brief How the projective solver solves its global step.
enum class GlobalStep {
  Auto,       ///< Chebyshev where its iteration contracts fast (rho <= 0.95), else direct
  Direct,     ///< the prefactored sparse Cholesky solve (exact each iteration)
  Chebyshev,  ///< one Jacobi sweep, Chebyshev-accelerated across iterations
};

/// @brief Parses "auto", "direct" (also "cholesky") or "chebyshev" (also "jacobi").
/// @throws InputError naming `flag` otherwise
GlobalStep parse_global_step(const std::string& name, const std::string& flag = "--global-step");
/// @brief The global step's name as parse_global_step() reads it.
const char* global_step_name(GlobalStep step);

/// @brief Settings of a solver.
struct SolverOptions {
  SolverKind kind = SolverKind::Projective;
  GlobalStep global_step = GlobalStep::Auto;  ///< Projective only
  int iterations =
      10;  ///< local/global iterations (Projective) or most Newton iterations (ImplicitEuler)
  double tolerance = 0;  ///< Projective: stop early once the update is below this fraction of the
                         ///< step's motion (0: always run `iterations`)
  double newton_tolerance = 1e-5;  ///< ImplicitEuler: stop once the gradient of the incremental
                                   ///< potential falls below this fraction of its first value
  int cg_iterations = 200;         ///< most conjugate-gradient iterations per Newton step
  double cg_tolerance = 1e-4;  ///< relative residual that ends conjugate gradients (inexact Newton)
  /// Projective: threads for the per-spring loops and the factors' solves; 0 lets the solver
  /// choose, by timing its first steps on one thread and on all the machine's cores. Results
  /// do not depend on it.
  int threads = 0;
};

/// @brief `tolerance` when it is a valid SolverOptions::tolerance (a fraction in [0, 1)).
/// @throws InputError naming `where` otherwise
double require_tolerance(double tolerance, const std::string& where);

/// @brief What one step cost.
struct StepInfo {
  int iterations = 0;         ///< nonlinear iterations done
  int linear_iterations = 0;  ///< conjugate-gradient iterations (ImplicitEuler)
  int factorizations = 0;     ///< Cholesky factorizations done in this step (Projective)
};

/// @brief A time integrator bound to one model.
class Solver {
 public:
  virtual ~Solver() = default;
  /// @brief Advances `state` by dt under `loads`. Deterministic for the same inputs.
  virtual StepInfo step(SimState& state, const StepLoads& loads, double dt) = 0;
  virtual SolverKind kind() const = 0;
};

/// @brief Makes the solver `options.kind` for `model` (which must outlive it).
/// @throws InputError when the model is invalid
std::unique_ptr<Solver> make_solver(const SpringModel& model, const SolverOptions& options);

/// @brief A step symplectic Euler is surely stable at for this model near rest:
/// 2 / (gamma + sqrt(gamma^2 + omega^2)), with omega^2 and 2 gamma bounded from above by
/// Gershgorin's theorem on M^-1/2 K M^-1/2 and M^-1/2 D M^-1/2 (springs and dampers).
double stable_step_bound(const SpringModel& model);

}  // namespace medspring
