#include <cmath>

#include "medspring/core/error.hpp"
#include "medspring/model/spring_forces.hpp"
#include "medspring/solve/solvers_impl.hpp"

namespace medspring {

SimState rest_state(const SpringModel& model) {
  SimState s;
  s.x = model.rest_positions;
  s.v = Eigen::VectorXd::Zero(model.rest_positions.size());
  return s;
}

SolverKind parse_solver(const std::string& name, const std::string& flag) {
  if (name == "symplectic" || name == "symplectic-euler" || name == "explicit")
    return SolverKind::SymplecticEuler;
  if (name == "implicit" || name == "implicit-euler" || name == "newton")
    return SolverKind::ImplicitEuler;
  if (name == "projective" || name == "fast" || name == "pd") return SolverKind::Projective;
  throw InputError(flag + " " + name,
                   "unknown solver; expected symplectic, implicit or projective");
}

const char* solver_name(SolverKind kind) {
  switch (kind) {
    case SolverKind::SymplecticEuler:
      return "symplectic";
    case SolverKind::ImplicitEuler:
      return "implicit";
    case SolverKind::Projective:
      return "projective";
  }
  return "unknown";
}

GlobalStep parse_global_step(const std::string& name, const std::string& flag) {
  if (name == "auto") return GlobalStep::Auto;
  if (name == "direct" || name == "cholesky") return GlobalStep::Direct;
  if (name == "chebyshev" || name == "jacobi") return GlobalStep::Chebyshev;
  throw InputError(flag + " " + name, "unknown global step; expected auto, direct or chebyshev");
}

const char* global_step_name(GlobalStep step) {
  switch (step) {
    case GlobalStep::Auto:
      return "auto";
    case GlobalStep::Direct:
      return "direct";
    case GlobalStep::Chebyshev:
      return "chebyshev";
  }
  return "unknown";
}

double require_tolerance(double tolerance, const std::string& where) {
  if (!(tolerance >= 0 && tolerance < 1))
    throw InputError(where, "expected a fraction of the step's motion in [0, 1)");
  return tolerance;
}

std::unique_ptr<Solver> make_solver(const SpringModel& model, const SolverOptions& options) {
  require_valid_model(model, "model");
  if (options.iterations < 1) throw InputError("solver iterations", "expected at least 1");
  require_tolerance(options.tolerance, "solver tolerance");
  switch (options.kind) {
    case SolverKind::SymplecticEuler:
      return std::make_unique<SymplecticEulerSolver>(model, options);
    case SolverKind::ImplicitEuler:
      return std::make_unique<ImplicitEulerSolver>(model, options);
    case SolverKind::Projective:
      return std::make_unique<ProjectiveSolver>(model, options);
  }
  return nullptr;
}

namespace {

// Largest eigenvalue of M^-1/2 A M^-1/2 bounded from above by Gershgorin's circles.
double gershgorin(const Eigen::SparseMatrix<double>& A, const Eigen::VectorXd& mass) {
  Eigen::VectorXd row = Eigen::VectorXd::Zero(A.rows());
  for (int c = 0; c < A.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(A, c); it; ++it)
      row[it.row()] += std::abs(it.value()) / std::sqrt(mass[it.row() / 3] * mass[it.col() / 3]);
  return row.size() ? row.maxCoeff() : 0.0;
}

}  // namespace

double stable_step_bound(const SpringModel& model) {
  // Symplectic Euler on M x'' + D x' + K x = 0 is stable when each mode's omega^2 dt^2 and
  // gamma dt stay in range; with omega_max^2 and gamma_max bounded from above (Gershgorin on
  // M^-1/2 K M^-1/2 and M^-1/2 D M^-1/2), dt < 2 / (gamma_max + sqrt(gamma_max^2 + omega_max^2))
  // keeps every mode stable. Dampers count: on a fine mesh they, not the springs, set the limit.
  // The volume term's rank-one part adds at most its own eigenvalue, coef u^T M^-1 u.
  Eigen::VectorXd u;
  const double coef = volume_rank_one(model, model.rest_positions, u);
  double volume_w2 = 0;
  for (int i = 0; coef > 0 && i < model.num_points(); ++i)
    volume_w2 += coef * u.segment<3>(3 * i).squaredNorm() / model.mass[i];
  const double w2 =
      gershgorin(stiffness_matrix(model, model.rest_positions, true), model.mass) + volume_w2;
  const double g = 0.5 * gershgorin(damping_matrix(model, model.rest_positions), model.mass);
  const double denom = g + std::sqrt(g * g + w2);
  return denom > 0 ? 2.0 / denom : std::numeric_limits<double>::infinity();
}

}  // namespace medspring
