#include <cmath>

#include "core/error.hpp"
#include "model/spring_forces.hpp"
#include "solve/solvers_impl.hpp"

namespace medspring {

SimState rest_state(const SpringModel& model) {
  SimState s;
  s.x = model.rest_positions;
  s.v = Eigen::VectorXd::Zero(model.rest_positions.size());
  return s;
}

SolverKind parse_solver(const std::string& name, const std::string& flag) {
  if (name == "symplectic" || name == "symplectic-euler" || name == "explicit") return SolverKind::SymplecticEuler;
  if (name == "implicit" || name == "implicit-euler" || name == "newton") return SolverKind::ImplicitEuler;
  if (name == "projective" || name == "fast" || name == "pd") return SolverKind::Projective;
  throw InputError(flag + " " + name, "unknown solver; expected symplectic, implicit or projective");
}

const char* solver_name(SolverKind kind) {
  switch (kind) {
    case SolverKind::SymplecticEuler: return "symplectic";
    case SolverKind::ImplicitEuler: return "implicit";
    case SolverKind::Projective: return "projective";
  }
  return "unknown";
}

std::unique_ptr<Solver> make_solver(const SpringModel& model, const SolverOptions& options) {
  require_valid_model(model, "model");
  if (options.iterations < 1) throw InputError("solver iterations", "expected at least 1");
  switch (options.kind) {
    case SolverKind::SymplecticEuler: return std::make_unique<SymplecticEulerSolver>(model, options);
    case SolverKind::ImplicitEuler: return std::make_unique<ImplicitEulerSolver>(model, options);
    case SolverKind::Projective: return std::make_unique<ProjectiveSolver>(model, options);
  }
  return nullptr;
}

double stable_step_bound(const SpringModel& model) {
  // omega_max^2 is the largest eigenvalue of M^-1/2 K M^-1/2; Gershgorin's circles bound it
  // from above (row sums of |K_ij| / sqrt(m_i m_j)), so the step below is safe, not a guess.
  const Eigen::SparseMatrix<double> K = stiffness_matrix(model, model.rest_positions, true);
  const int n = model.num_points();
  Eigen::VectorXd row(3 * n);
  row.setZero();
  for (int c = 0; c < K.outerSize(); ++c)
    for (Eigen::SparseMatrix<double>::InnerIterator it(K, c); it; ++it)
      row[it.row()] += std::abs(it.value()) / std::sqrt(model.mass[it.row() / 3] * model.mass[it.col() / 3]);
  const double lambda = row.maxCoeff();
  if (lambda <= 0) return std::numeric_limits<double>::infinity();
  // Symplectic Euler on x'' + 2 z x' + w^2 x = 0 is stable for dt < 2 / (w + c/m) or so:
  // damping narrows the range.
  double cmax = 0;
  for (int i = 0; i < n; ++i) cmax = std::max(cmax, model.point_damping[i] / model.mass[i]);
  return 2.0 / (std::sqrt(lambda) + cmax);
}

}  // namespace medspring
