#include "medspring/interact/coupling.hpp"

#include <algorithm>
#include <cmath>

#include "medspring/core/error.hpp"

namespace medspring {

Vec3 coupling_force(const VirtualCoupling& c, const Vec3& device, const Vec3& device_velocity,
                    const Vec3& tool, const Vec3& tool_velocity) {
  Vec3 f = c.stiffness * (device - tool) + c.damping * (device_velocity - tool_velocity);
  const double n = f.norm();
  if (n > c.max_force) f *= c.max_force / n;
  return f;
}

CoupledGrasp::CoupledGrasp(const SpringModel& model, std::vector<int> points,
                           const VirtualCoupling& coupling, double dt)
    : m_coupling(coupling) {
  if (points.empty()) throw InputError("grasp", "expected at least one point to grasp");
  for (int p : points)
    if (p < 0 || p >= model.num_points())
      throw InputError("grasp point " + std::to_string(p), "is not a point of the model");
  if (!(coupling.stiffness >= 0) || !(coupling.damping >= 0) || !(coupling.max_force > 0))
    throw InputError(
        "coupling",
        "expected stiffness >= 0 N/m, damping >= 0 N s/m and a positive force limit in N");
  if (!(dt > 0)) throw InputError("dt", "expected a positive step in seconds");
  m_points = std::move(points);
  for (int p : m_points) m_patch_mass += model.mass[p];
  for (int p : m_points) m_share.push_back(model.mass[p] / m_patch_mass);
  m_k = coupling.stiffness;
  m_b = coupling.damping;
  if (coupling.cap_to_patch) {
    m_k = std::min(m_k, m_patch_mass / (dt * dt));
    m_b = std::min(std::max(m_b, std::min(m_k * dt, m_patch_mass / dt)), m_patch_mass / dt);
  }
}

void CoupledGrasp::centroid(const SimState& s, Vec3& x, Vec3& v) const {
  x.setZero();
  v.setZero();
  for (size_t k = 0; k < m_points.size(); ++k) {
    x += m_share[k] * s.x.segment<3>(3 * m_points[k]);
    v += m_share[k] * s.v.segment<3>(3 * m_points[k]);
  }
}

void CoupledGrasp::set_device(const SimState& state, const Vec3& position, const Vec3& velocity) {
  if (!m_placed) {
    Vec3 x, v;
    centroid(state, x, v);
    m_offset = x - position;
    m_placed = true;
  }
  m_device = position;
  m_device_velocity = velocity;
}

void CoupledGrasp::apply(const SpringModel&, const SimState& state, double, StepLoads& loads) {
  m_work = 0;  // an external force: the simulation counts its work
  if (!m_placed) {
    m_reaction.setZero();
    return;
  }
  Vec3 x, v;
  centroid(state, x, v);
  VirtualCoupling c = m_coupling;
  c.stiffness = m_k;
  c.damping = m_b;
  const Vec3 f = coupling_force(c, m_device + m_offset, m_device_velocity, x, v);
  for (size_t k = 0; k < m_points.size(); ++k)
    loads.force.segment<3>(3 * m_points[k]) += m_share[k] * f;
  m_reaction = -f;
}

}  // namespace medspring
