#include "medspring/model/spring_model.hpp"

#include <algorithm>
#include <cmath>

#include "medspring/core/error.hpp"
#include "medspring/model/spring_forces.hpp"

namespace medspring {

const char* family_name(SpringFamily f) {
  switch (f) {
    case SpringFamily::Structural:
      return "structural";
    case SpringFamily::Angular:
      return "angular";
    case SpringFamily::Return:
      return "return";
    case SpringFamily::Skeleton:
      return "skeleton";
    case SpringFamily::Tie:
      return "tie";
  }
  return "unknown";
}

const char* damper_mode_name(DamperMode mode) {
  switch (mode) {
    case DamperMode::AlongSpring:
      return "along-spring";
    case DamperMode::Isotropic:
      return "isotropic";
    case DamperMode::AlongSpringEverywhere:
      return "along-spring-everywhere";
  }
  return "unknown";
}

DamperMode parse_damper_mode(const std::string& name, const std::string& where) {
  for (DamperMode m :
       {DamperMode::AlongSpring, DamperMode::Isotropic, DamperMode::AlongSpringEverywhere})
    if (name == damper_mode_name(m)) return m;
  throw InputError(where, "is \"" + name +
                              "\"; expected \"along-spring\", \"isotropic\" or "
                              "\"along-spring-everywhere\"");
}

void rest_bounds(const SpringModel& model, Vec3& lo, Vec3& hi, bool surface_only) {
  const int n = surface_only ? model.surface_points : model.num_points();
  lo = hi = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    const Vec3 p = model.rest_positions.segment<3>(3 * i);
    lo = i == 0 ? p : Vec3(lo.cwiseMin(p));
    hi = i == 0 ? p : Vec3(hi.cwiseMax(p));
  }
}

int SpringModel::count(SpringFamily f) const {
  return static_cast<int>(std::count_if(springs.begin(), springs.end(),
                                        [&](const Spring& s) { return s.family == f; }));
}

std::string validate_model(const SpringModel& m) {
  const int n = m.num_points();
  if (n == 0) return "has no points";
  if (m.rest_positions.size() != 3 * n)
    return "has " + std::to_string(m.rest_positions.size()) + " coordinates for " +
           std::to_string(n) + " points";
  if (m.point_damping.size() != n)
    return "has point damping for " + std::to_string(m.point_damping.size()) + " of " +
           std::to_string(n) + " points";
  if (!m.rest_positions.allFinite()) return "has non-finite rest positions";
  for (int i = 0; i < n; ++i) {
    if (!(m.mass[i] > 0) || !std::isfinite(m.mass[i]))
      return "point " + std::to_string(i) + " has mass " + std::to_string(m.mass[i]) +
             "; expected a positive mass in kg";
    if (!(m.point_damping[i] >= 0) || !std::isfinite(m.point_damping[i]))
      return "point " + std::to_string(i) + " has damping " + std::to_string(m.point_damping[i]) +
             "; expected >= 0 N s/m";
  }
  for (size_t s = 0; s < m.springs.size(); ++s) {
    const Spring& sp = m.springs[s];
    const std::string name = std::string(family_name(sp.family)) + " spring " + std::to_string(s);
    if (sp.count < 1 || sp.count > 3)
      return name + " has " + std::to_string(sp.count) + " points; expected 1 to 3";
    for (int k = 0; k < sp.count; ++k) {
      if (sp.points[k] < 0 || sp.points[k] >= n)
        return name + " refers to point " + std::to_string(sp.points[k]) + " of " +
               std::to_string(n);
      if (!std::isfinite(sp.weights[k])) return name + " has a non-finite weight";
    }
    if (!(sp.stiffness >= 0) || !std::isfinite(sp.stiffness))
      return name + " has stiffness " + std::to_string(sp.stiffness) +
             "; expected a finite value >= 0 N/m";
    if (!(sp.damping >= 0) || !std::isfinite(sp.damping))
      return name + " has damping " + std::to_string(sp.damping) +
             "; expected a finite value >= 0 N s/m";
    if (!(sp.rest >= 0) || !std::isfinite(sp.rest))
      return name + " has rest length " + std::to_string(sp.rest) + "; expected >= 0 m";
    if (!sp.offset.allFinite()) return name + " has a non-finite anchor";
    if (sp.cluster < -1 || sp.cluster >= m.clusters)
      return name + " is in cluster " + std::to_string(sp.cluster) + " of " +
             std::to_string(m.clusters);
    if (sp.cluster >= 0 && !(sp.rest_vector - sp.vector(m.rest_positions)).isZero(1e-9))
      return name + " has a rest vector that is not its vector at the rest positions";
  }
  for (const Face& f : m.surface_faces)
    for (int v : f)
      if (v < 0 || v >= m.surface_points)
        return "a surface face refers to point " + std::to_string(v) + " beyond the surface points";
  if (!std::isfinite(m.volume_modulus) || m.volume_modulus < 0)
    return "has volume modulus " + std::to_string(m.volume_modulus) + "; expected >= 0 Pa";
  if (m.volume_modulus > 0) {
    const double v0 = enclosed_volume(m, m.rest_positions);
    if (!(v0 > 0))
      return "has a volume term, but its surface faces enclose " + std::to_string(v0 * 1e6) +
             " ml at rest; expected a positive volume (closed faces wound outward)";
    if (std::abs(m.rest_volume - v0) > 1e-9 * v0)
      return "has a volume term whose rest volume is " + std::to_string(m.rest_volume * 1e6) +
             " ml, but its faces enclose " + std::to_string(v0 * 1e6) +
             " ml at rest; expected the faces' own volume";
  }
  return {};
}

void set_volume_modulus(SpringModel& model, double modulus) {
  model.volume_modulus = modulus;
  model.rest_volume = modulus != 0 ? enclosed_volume(model, model.rest_positions) : 0.0;
}

void require_valid_model(const SpringModel& model, const std::string& name) {
  if (const std::string p = validate_model(model); !p.empty()) throw InputError(name, p);
}

Spring make_spring(std::initializer_list<std::pair<int, double>> stencil, const Vec3& offset,
                   SpringFamily family, const FamilyParameters& p, const Eigen::VectorXd& x0,
                   double scale) {
  MEDSPRING_ASSERT(stencil.size() >= 1 && stencil.size() <= 3, "a spring acts on 1 to 3 points");
  Spring s;
  for (const auto& [pt, w] : stencil) {
    s.points[s.count] = pt;
    s.weights[s.count] = w;
    ++s.count;
  }
  s.offset = offset;
  s.rest = family == SpringFamily::Return ? 0.0 : s.vector(x0).norm();
  s.stiffness = scale * p.stiffness;
  s.damping = scale * p.damping;
  s.family = family;
  s.rest_vector = s.vector(x0);
  return s;
}

void set_family_parameters(SpringModel& model, SpringFamily family, const FamilyParameters& p) {
  FamilyParameters& nominal = model.families[static_cast<int>(family)];
  for (Spring& s : model.springs) {
    if (s.family != family) continue;
    s.stiffness =
        nominal.stiffness > 0 ? s.stiffness / nominal.stiffness * p.stiffness : p.stiffness;
    s.damping = nominal.damping > 0 ? s.damping / nominal.damping * p.damping : p.damping;
  }
  nominal = p;
}

void scale_family(SpringModel& model, SpringFamily family, double factor) {
  FamilyParameters& nominal = model.families[static_cast<int>(family)];
  nominal.stiffness *= factor;
  nominal.damping *= factor;
  for (Spring& s : model.springs)
    if (s.family == family) {
      s.stiffness *= factor;
      s.damping *= factor;
    }
}

}  // namespace medspring
