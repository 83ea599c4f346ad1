#include <cmath>

#include "medspring/model/cluster_rotation.hpp"
#include "medspring/model/spring_forces.hpp"
#include "medspring/solve/solvers_impl.hpp"

namespace medspring {

ImplicitEulerSolver::ImplicitEulerSolver(const SpringModel& model, const SolverOptions& options)
    : m_model(model), m_options(options) {}

void ImplicitEulerSolver::mask_fixed(Eigen::VectorXd& v) const {
  for (int i = 0; i < m_model.num_points(); ++i)
    if (m_is_fixed[i]) v.segment<3>(3 * i).setZero();
}

double ImplicitEulerSolver::objective(const Eigen::VectorXd& z) const {
  double phi = 0;
  const double h2 = m_dt * m_dt;
  for (int i = 0; i < m_model.num_points(); ++i) {
    const Vec3 a = z.segment<3>(3 * i) - m_inertia.segment<3>(3 * i);
    phi += 0.5 * m_model.mass[i] * a.squaredNorm() / h2;
    const Vec3 dz = z.segment<3>(3 * i) - m_x0.segment<3>(3 * i);
    phi += 0.5 * m_model.point_damping[i] * dz.squaredNorm() / m_dt;
  }
  const std::vector<Mat3> R = cluster_rotations(m_model, z);
  for (size_t s = 0; s < m_model.springs.size(); ++s) {
    const Spring& sp = m_model.springs[s];
    phi += sp.cluster >= 0
               ? 0.5 * sp.stiffness * (sp.vector(z) - R[sp.cluster] * sp.rest_vector).squaredNorm()
               : spring_energy(sp.vector(z), sp.rest, sp.stiffness);
    if (sp.damping > 0) {
      const Vec3 dd = sp.vector(z) - sp.vector(m_x0);
      phi += 0.5 * dd.dot(m_damper[s] * dd) / m_dt;
    }
  }
  if (m_fext.size()) phi -= m_fext.dot(z);
  return phi + volume_energy(m_model, z);
}

void ImplicitEulerSolver::gradient(const Eigen::VectorXd& z, Eigen::VectorXd& g) const {
  const double h2 = m_dt * m_dt;
  g.resize(z.size());
  for (int i = 0; i < m_model.num_points(); ++i)
    g.segment<3>(3 * i) =
        m_model.mass[i] * (z.segment<3>(3 * i) - m_inertia.segment<3>(3 * i)) / h2 +
        m_model.point_damping[i] * (z.segment<3>(3 * i) - m_x0.segment<3>(3 * i)) / m_dt;
  const std::vector<Mat3> R = cluster_rotations(m_model, z);
  for (size_t s = 0; s < m_model.springs.size(); ++s) {
    const Spring& sp = m_model.springs[s];
    const Vec3 d = sp.vector(z);
    // A clustered spring's gradient at its cluster's best rotation (cluster_rotation.hpp).
    Vec3 gd = sp.cluster >= 0 ? Vec3(sp.stiffness * (d - R[sp.cluster] * sp.rest_vector))
                              : spring_gradient(d, sp.rest, sp.stiffness);
    if (sp.damping > 0) gd += m_damper[s] * (d - sp.vector(m_x0)) / m_dt;
    for (int k = 0; k < sp.count; ++k) g.segment<3>(3 * sp.points[k]) += sp.weights[k] * gd;
  }
  if (m_fext.size()) g -= m_fext;
  m_volume_force.setZero(z.size());
  add_volume_forces(m_model, z, m_volume_force);
  g -= m_volume_force;
  mask_fixed(g);
}

void ImplicitEulerSolver::hessian_times(const Eigen::VectorXd& p, Eigen::VectorXd& out) const {
  const double h2 = m_dt * m_dt;
  out.resize(p.size());
  for (int i = 0; i < m_model.num_points(); ++i)
    out.segment<3>(3 * i) =
        (m_model.mass[i] / h2 + m_model.point_damping[i] / m_dt) * p.segment<3>(3 * i);
  for (size_t s = 0; s < m_model.springs.size(); ++s) {
    const Spring& sp = m_model.springs[s];
    Vec3 dp = Vec3::Zero();
    for (int k = 0; k < sp.count; ++k) dp += sp.weights[k] * p.segment<3>(3 * sp.points[k]);
    const Vec3 hd = m_hessian[s] * dp;
    for (int k = 0; k < sp.count; ++k) out.segment<3>(3 * sp.points[k]) += sp.weights[k] * hd;
  }
  // The volume term's rank-one part (its pressure part left out, like the springs' clamped one).
  if (m_volume_coef > 0) out += (m_volume_coef * m_volume_u.dot(p)) * m_volume_u;
  mask_fixed(out);
}

// The step's fixed data: start, inertia, loads, and the dampers frozen at the step's start
// (along each spring's current direction, or isotropic).
void ImplicitEulerSolver::begin_step(const SimState& s, const StepLoads& loads, double dt) {
  const int n = m_model.num_points();
  m_dt = dt;
  m_x0 = s.x;
  m_inertia = s.x + dt * s.v;
  m_fext = loads.force.size() == 3 * n ? loads.force : Eigen::VectorXd();
  m_is_fixed.assign(n, 0);
  for (int i : loads.fixed) m_is_fixed[i] = 1;
  m_damper.resize(m_model.springs.size());
  for (size_t k = 0; k < m_model.springs.size(); ++k) {
    const Spring& sp = m_model.springs[k];
    const Vec3 d = sp.vector(s.x);
    const double len = d.norm();
    if (m_model.damper_mode == DamperMode::Isotropic || len < 1e-12)
      m_damper[k] = sp.damping * Mat3::Identity();
    else
      m_damper[k] = sp.damping * (d / len) * (d / len).transpose();
  }
}

// The springs' Hessian blocks and the volume term's rank-one part at z, and the Hessian's
// diagonal into diag (the Jacobi preconditioner's).
void ImplicitEulerSolver::linearize(const Eigen::VectorXd& z, Eigen::VectorXd& diag) {
  const int n = m_model.num_points();
  const double dt = m_dt;
  for (size_t k = 0; k < m_model.springs.size(); ++k) {
    const Spring& sp = m_model.springs[k];
    // Clustered springs: k I, their Hessian without the rotation's coupling (positive definite).
    const Mat3 H = sp.cluster >= 0 ? Mat3(sp.stiffness * Mat3::Identity())
                                   : spring_hessian(sp.vector(z), sp.rest, sp.stiffness, true);
    m_hessian[k] = H + m_damper[k] / dt;
  }
  m_volume_coef = volume_rank_one(m_model, z, m_volume_u);
  diag.setZero();
  for (int i = 0; i < n; ++i)
    diag.segment<3>(3 * i).setConstant(m_model.mass[i] / (dt * dt) + m_model.point_damping[i] / dt);
  for (size_t k = 0; k < m_model.springs.size(); ++k) {
    const Spring& sp = m_model.springs[k];
    for (int a = 0; a < sp.count; ++a)
      diag.segment<3>(3 * sp.points[a]) += sp.weights[a] * sp.weights[a] * m_hessian[k].diagonal();
  }
  if (m_volume_coef > 0) diag += m_volume_coef * m_volume_u.cwiseAbs2();
}

// Backtracking line search on Phi (Armijo) from z along dz, g the gradient at z.
Eigen::VectorXd ImplicitEulerSolver::line_search(const Eigen::VectorXd& z,
                                                 const Eigen::VectorXd& dz,
                                                 const Eigen::VectorXd& g) const {
  const double phi0 = objective(z);
  const double slope = g.dot(dz);
  double step = 1.0;
  Eigen::VectorXd trial = z + dz;
  while (step > 1e-4 && objective(trial) > phi0 + 1e-4 * step * slope) {
    step *= 0.5;
    trial = z + step * dz;
  }
  return trial;
}

StepInfo ImplicitEulerSolver::step(SimState& s, const StepLoads& loads, double dt) {
  StepInfo info;
  const int n = m_model.num_points();
  begin_step(s, loads, dt);
  Eigen::VectorXd z = m_inertia;
  for (size_t c = 0; c < loads.fixed.size(); ++c)
    z.segment<3>(3 * loads.fixed[c]) = loads.targets[c];

  // Jacobi preconditioner needs the Hessian's diagonal; CG vectors are reused.
  Eigen::VectorXd g, dz, r, p, q, zprec, diag(3 * n);
  m_hessian.resize(m_model.springs.size());
  double g0 = -1;
  for (int it = 0; it < m_options.iterations; ++it) {
    gradient(z, g);
    const double gnorm = g.norm();
    if (g0 < 0) g0 = gnorm;
    if (gnorm == 0 || gnorm < m_options.newton_tolerance * g0) break;
    linearize(z, diag);
    // Preconditioned conjugate gradients on H dz = -g (fixed DOFs masked out).
    dz.setZero(3 * n);
    r = -g;
    zprec = r.cwiseQuotient(diag);
    p = zprec;
    double rz = r.dot(zprec);
    const double r0 = r.norm();
    int cg = 0;
    for (; cg < m_options.cg_iterations && r.norm() > m_options.cg_tolerance * r0; ++cg) {
      hessian_times(p, q);
      const double pq = p.dot(q);
      if (pq <= 0) break;
      const double alpha = rz / pq;
      dz += alpha * p;
      r -= alpha * q;
      zprec = r.cwiseQuotient(diag);
      const double rz_new = r.dot(zprec);
      p = zprec + (rz_new / rz) * p;
      rz = rz_new;
    }
    info.linear_iterations += cg;
    z = line_search(z, dz, g);
    ++info.iterations;
  }
  s.v = (z - m_x0) / dt;
  s.x = z;
  s.time += dt;
  return info;
}

}  // namespace medspring
