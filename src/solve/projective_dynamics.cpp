#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/log.hpp"
#include "solve/solvers_impl.hpp"

namespace medspring {

ProjectiveSolver::ProjectiveSolver(const SpringModel& model, const SolverOptions& options)
    : m_model(model), m_options(options) {
  for (size_t s = 0; s < model.springs.size(); ++s) (model.springs[s].rest > 0 ? m_projected : m_linear).push_back(static_cast<int>(s));
  if (model.damper_mode == DamperMode::AlongSpring) {
    bool any = std::any_of(model.springs.begin(), model.springs.end(), [](const Spring& s) { return s.damping > 0; });
    if (any) logger().debug("projective solver: spring dampers act on the whole relative velocity (isotropic)");
  }
}

bool ProjectiveSolver::prepare(double dt, const std::vector<int>& fixed) {
  if (dt == m_dt && fixed == m_fixed) return false;
  m_dt = dt;
  m_fixed = fixed;
  const int n = m_model.num_points();
  m_free_index.assign(n, -1);
  m_fixed_index.assign(n, -1);
  int nf = 0, nc = 0;
  {
    size_t c = 0;
    for (int i = 0; i < n; ++i) {
      if (c < fixed.size() && fixed[c] == i) {
        m_fixed_index[i] = nc++;
        ++c;
      } else {
        m_free_index[i] = nf++;
      }
    }
  }
  // Global matrix S = M/dt^2 + C/dt + sum (k + c/dt) A^T A, the same for x, y and z.
  std::vector<Eigen::Triplet<double>> ff, fc;
  auto add = [&](int i, int j, double v) {
    if (m_free_index[i] < 0) return;
    if (m_free_index[j] >= 0) ff.emplace_back(m_free_index[i], m_free_index[j], v);
    else fc.emplace_back(m_free_index[i], m_fixed_index[j], v);
  };
  for (int i = 0; i < n; ++i) add(i, i, m_model.mass[i] / (dt * dt) + m_model.point_damping[i] / dt);
  for (const Spring& s : m_model.springs) {
    const double k = s.stiffness + s.damping / dt;
    if (k == 0) continue;
    for (int a = 0; a < s.count; ++a)
      for (int b = 0; b < s.count; ++b) add(s.points[a], s.points[b], k * s.weights[a] * s.weights[b]);
  }
  Eigen::SparseMatrix<double> S(nf, nf);
  S.setFromTriplets(ff.begin(), ff.end());
  m_coupling.resize(nf, nc);
  m_coupling.setFromTriplets(fc.begin(), fc.end());
  m_factor.compute(S);
  if (m_factor.info() != Eigen::Success)
    throw InputError("projective solver", "the global matrix is not positive definite (are all masses positive?)");
  m_rhs.resize(nf, 3);
  m_z.resize(nf, 3);
  m_fixed_pos.resize(nc, 3);
  return true;
}

StepInfo ProjectiveSolver::step(SimState& s, const StepLoads& loads, double dt) {
  StepInfo info;
  if (prepare(dt, loads.fixed)) info.factorizations = 1;
  const int n = m_model.num_points();
  const bool has_force = loads.force.size() == 3 * n;
  for (size_t c = 0; c < loads.fixed.size(); ++c) m_fixed_pos.row(m_fixed_index[loads.fixed[c]]) = loads.targets[c].transpose();

  // The part of the right-hand side that does not change between iterations:
  // M (x + dt v) / dt^2 + C x / dt + f_ext, the dampers' c/dt A^T A x, and the zero-length
  // springs' k A^T (0 - b), minus the coupling to fixed points.
  Eigen::MatrixX3d base = Eigen::MatrixX3d::Zero(m_rhs.rows(), 3);
  auto add_row = [&](int i, const Vec3& v) {
    if (m_free_index[i] >= 0) base.row(m_free_index[i]) += v.transpose();
  };
  for (int i = 0; i < n; ++i) {
    Vec3 r = m_model.mass[i] * (s.x.segment<3>(3 * i) + dt * s.v.segment<3>(3 * i)) / (dt * dt) +
             m_model.point_damping[i] * s.x.segment<3>(3 * i) / dt;
    if (has_force) r += loads.force.segment<3>(3 * i);
    add_row(i, r);
  }
  for (const Spring& sp : m_model.springs) {
    if (sp.damping == 0) continue;
    // c/dt A^T (A x): the damper pulls toward the start-of-step relative position.
    const Vec3 ax = sp.vector(s.x) - sp.offset;
    for (int a = 0; a < sp.count; ++a) add_row(sp.points[a], (sp.damping / dt) * sp.weights[a] * ax);
  }
  for (int si : m_linear) {
    const Spring& sp = m_model.springs[si];
    for (int a = 0; a < sp.count; ++a) add_row(sp.points[a], -sp.stiffness * sp.weights[a] * sp.offset);
  }
  if (m_fixed_pos.rows() > 0) base -= m_coupling * m_fixed_pos;

  // Initial guess: the inertial prediction, with prescribed points at their targets.
  Eigen::VectorXd z = s.x + dt * s.v;
  for (size_t c = 0; c < loads.fixed.size(); ++c) z.segment<3>(3 * loads.fixed[c]) = loads.targets[c];
  const double scale = std::max(1e-12, (dt * s.v).norm());
  for (int it = 0; it < m_options.iterations; ++it) {
    // Local step: each spring's d projected onto the sphere of its rest length.
    m_rhs = base;
    for (int si : m_projected) {
      const Spring& sp = m_model.springs[si];
      const Vec3 d = sp.vector(z);
      const double len = d.norm();
      const Vec3 p = len > 1e-12 ? Vec3(sp.rest / len * d) : Vec3(sp.rest, 0, 0);
      const Vec3 q = sp.stiffness * (p - sp.offset);
      for (int a = 0; a < sp.count; ++a)
        if (m_free_index[sp.points[a]] >= 0) m_rhs.row(m_free_index[sp.points[a]]) += (sp.weights[a] * q).transpose();
    }
    // Global step: one solve with the prefactored matrix, three right-hand sides.
    m_z = m_factor.solve(m_rhs);
    double change = 0;
    for (int i = 0; i < n; ++i) {
      const int r = m_free_index[i];
      if (r < 0) continue;
      const Vec3 zi = m_z.row(r).transpose();
      change = std::max(change, (zi - z.segment<3>(3 * i)).norm());
      z.segment<3>(3 * i) = zi;
    }
    ++info.iterations;
    if (m_options.tolerance > 0 && change < m_options.tolerance * scale) break;
  }
  s.v = (z - s.x) / dt;
  s.x = z;
  s.time += dt;
  return info;
}

}  // namespace medspring
