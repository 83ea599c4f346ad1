#include <algorithm>
#include <cmath>

#include "core/error.hpp"
#include "core/log.hpp"
#include "solve/solvers_impl.hpp"

namespace medspring {

ProjectiveSolver::ProjectiveSolver(const SpringModel& model, const SolverOptions& options)
    : m_model(model), m_options(options), m_projected(model, true) {
  m_projected.set_threads(options.threads);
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
  m_free.clear();
  int nf = 0, nc = 0;
  {
    size_t c = 0;
    for (int i = 0; i < n; ++i) {
      if (c < fixed.size() && fixed[c] == i) {
        m_fixed_index[i] = nc++;
        ++c;
      } else {
        m_free_index[i] = nf++;
        m_free.push_back(i);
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
  m_matrix.resize(nf, nf);
  m_matrix.setFromTriplets(ff.begin(), ff.end());
  const Eigen::SparseMatrix<double>& S = m_matrix;
  m_coupling.resize(nf, nc);
  m_coupling.setFromTriplets(fc.begin(), fc.end());
  if (!m_factor.factor(S, m_options.threads))
    throw InputError("projective solver", "the global matrix is not positive definite (are all masses positive?)");
  logger().debug("projective solver: {} free points, {} nonzeros in the matrix, {} in its factor", nf, S.nonZeros(),
                 m_factor.nonzeros());
  m_rhs.assign(3 * static_cast<size_t>(nf), 0.0);
  m_base.assign(3 * static_cast<size_t>(nf), 0.0);
  m_full.assign(3 * static_cast<size_t>(n), 0.0);
  m_fixed_pos.resize(nc, 3);
  m_start_pos.resize(nf, 3);
  return true;
}

StepInfo ProjectiveSolver::step(SimState& s, const StepLoads& loads, double dt) {
  StepInfo info;
  if (prepare(dt, loads.fixed)) info.factorizations = 1;
  const int n = m_model.num_points();
  const int nf = static_cast<int>(m_free.size());
  const bool has_force = loads.force.size() == 3 * n;
  for (size_t c = 0; c < loads.fixed.size(); ++c) m_fixed_pos.row(m_fixed_index[loads.fixed[c]]) = loads.targets[c].transpose();

  // The part of the right-hand side that does not change between iterations:
  // M (x + dt v) / dt^2 + C x / dt + f_ext, the dampers' c/dt A^T A x, and the zero-length
  // springs' k A^T (0 - b), minus the coupling to fixed points.
  std::fill(m_full.begin(), m_full.end(), 0.0);
  for (int i = 0; i < n; ++i) {
    Vec3 r = m_model.mass[i] * (s.x.segment<3>(3 * i) + dt * s.v.segment<3>(3 * i)) / (dt * dt) +
             m_model.point_damping[i] * s.x.segment<3>(3 * i) / dt;
    if (has_force) r += loads.force.segment<3>(3 * i);
    for (int a = 0; a < 3; ++a) m_full[3 * i + a] = r[a];
  }
  for (const Spring& sp : m_model.springs) {
    const bool projected = sp.rest > 0 || sp.frame >= 0;  // has a local step
    if (sp.damping == 0 && projected) continue;
    // Damper: c/dt A^T (A x), pulling toward the start-of-step relative position.
    // Zero-length spring: k A^T (-b), toward its anchor.
    const Vec3 ax = sp.vector(s.x) - sp.offset;
    const Vec3 q = (sp.damping / dt) * ax - (projected ? Vec3::Zero() : Vec3(sp.stiffness * sp.offset));
    for (int a = 0; a < sp.count; ++a)
      for (int c = 0; c < 3; ++c) m_full[3 * sp.points[a] + c] += sp.weights[a] * q[c];
  }
  for (int r = 0; r < nf; ++r)
    for (int c = 0; c < 3; ++c) m_base[3 * r + c] = m_full[3 * m_free[r] + c];
  if (m_fixed_pos.rows() > 0) {
    const Eigen::MatrixX3d coupled = m_coupling * m_fixed_pos;
    for (int r = 0; r < nf; ++r)
      for (int c = 0; c < 3; ++c) m_base[3 * r + c] -= coupled(r, c);
  }
  // Solve for the motion u = z - x0 of the free points, S u = rhs - S x0: the factor's
  // single-precision error then scales with this step's motion, not with the positions.
  for (int r = 0; r < nf; ++r) m_start_pos.row(r) = s.x.segment<3>(3 * m_free[r]).transpose();
  {
    const Eigen::MatrixX3d sx = m_matrix * m_start_pos;
    for (int r = 0; r < nf; ++r)
      for (int c = 0; c < 3; ++c) m_base[3 * r + c] -= sx(r, c);
  }

  // Initial guess: the inertial prediction, with prescribed points at their targets.
  Eigen::VectorXd z = s.x + dt * s.v;
  for (size_t c = 0; c < loads.fixed.size(); ++c) z.segment<3>(3 * loads.fixed[c]) = loads.targets[c];
  const double scale = std::max(1e-12, (dt * s.v).norm());
  for (int it = 0; it < m_options.iterations; ++it) {
    // Local step: each spring's d projected onto the sphere of its rest length.
    std::fill(m_full.begin(), m_full.end(), 0.0);
    m_projected.add_projections(z.data(), m_full.data(), it > 0);
    for (int r = 0; r < nf; ++r)
      for (int c = 0; c < 3; ++c) m_rhs[3 * r + c] = m_base[3 * r + c] + m_full[3 * m_free[r] + c];
    // Global step: one solve with the prefactored matrix, x, y and z together.
    m_factor.solve(m_rhs.data());
    double change = 0;
    for (int r = 0; r < nf; ++r) {
      double* zi = z.data() + 3 * m_free[r];
      const double nx = m_start_pos(r, 0) + m_rhs[3 * r], ny = m_start_pos(r, 1) + m_rhs[3 * r + 1],
                   nz = m_start_pos(r, 2) + m_rhs[3 * r + 2];
      const double dx = nx - zi[0], dy = ny - zi[1], dz = nz - zi[2];
      change = std::max(change, dx * dx + dy * dy + dz * dz);
      zi[0] = nx;
      zi[1] = ny;
      zi[2] = nz;
    }
    ++info.iterations;
    if (m_options.tolerance > 0 && std::sqrt(change) < m_options.tolerance * scale) break;
  }
  s.v = (z - s.x) / dt;
  s.x = z;
  s.time += dt;
  return info;
}

}  // namespace medspring
