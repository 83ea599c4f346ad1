#include "medspring/model/spring_forces.hpp"
#include "medspring/solve/solvers_impl.hpp"

namespace medspring {

SymplecticEulerSolver::SymplecticEulerSolver(const SpringModel& model, const SolverOptions& options)
    : m_model(model), m_kernels(model, false) {
  m_kernels.set_threads(options.threads);
}

StepInfo SymplecticEulerSolver::step(SimState& s, const StepLoads& loads, double dt) {
  const int n = m_model.num_points();
  m_force.setZero(3 * n);
  if (loads.force.size() == 3 * n) m_force = loads.force;
  m_kernels.add_forces(s.x.data(), s.v.data(), m_model.damper_mode, m_force.data());
  add_volume_forces(m_model, s.x, m_force);
  for (int i = 0; i < n; ++i) {
    const double c = m_model.point_damping[i];
    s.v.segment<3>(3 * i) +=
        (dt / m_model.mass[i]) * (m_force.segment<3>(3 * i) - c * s.v.segment<3>(3 * i));
    s.x.segment<3>(3 * i) += dt * s.v.segment<3>(3 * i);
  }
  // Prescribed points end where they are told; their velocity is what got them there.
  for (size_t c = 0; c < loads.fixed.size(); ++c) {
    const int i = loads.fixed[c];
    const Vec3 before = s.x.segment<3>(3 * i) - dt * s.v.segment<3>(3 * i);
    s.x.segment<3>(3 * i) = loads.targets[c];
    s.v.segment<3>(3 * i) = (loads.targets[c] - before) / dt;
  }
  s.time += dt;
  StepInfo info;
  info.iterations = 1;
  return info;
}

}  // namespace medspring
