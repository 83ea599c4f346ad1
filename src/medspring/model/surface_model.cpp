#include "medspring/model/surface_model.hpp"

#include "medspring/core/error.hpp"
#include "medspring/mesh/topology.hpp"

namespace medspring {

SpringModel build_surface_model(const TriMesh& mesh, const SurfaceModelOptions& o) {
  if (const std::string bad = validate_indices(mesh); !bad.empty()) throw InputError("mesh", bad);
  const TopologyReport report = check_topology(mesh);
  if (!report.closed || !report.manifold || !report.oriented)
    throw InputError("mesh",
                     report.problems() + "; expected a closed, oriented 2-manifold surface");
  if (!(o.total_mass_kg > 0)) throw InputError("total mass", "expected a positive mass in kg");
  for (const auto* f : {&o.structural, &o.angular, &o.return_springs})
    if (!(f->stiffness >= 0) || !(f->damping >= 0) || !std::isfinite(f->stiffness) ||
        !std::isfinite(f->damping))
      throw InputError("spring parameters", "expected finite stiffness and damping >= 0");

  const int n = mesh.num_vertices();
  const MeshTopology topo = build_topology(mesh);
  SpringModel m;
  m.surface_points = n;
  m.surface_faces = mesh.faces;
  m.damper_mode = o.damper_mode;
  m.rest_positions.resize(3 * n);
  for (int i = 0; i < n; ++i)
    m.rest_positions.segment<3>(3 * i) = o.mesh_units_to_m * mesh.vertices[i];
  const Eigen::VectorXd& x0 = m.rest_positions;

  // Masses: a third of each incident triangle's area, or equal.
  m.mass = Eigen::VectorXd::Zero(n);
  if (o.mass_from_area) {
    for (int f = 0; f < mesh.num_faces(); ++f) {
      const double a = face_area(mesh, f) / 3.0;
      for (int v : mesh.faces[f]) m.mass[v] += a;
    }
    m.mass *= o.total_mass_kg / m.mass.sum();
  } else {
    m.mass.setConstant(o.total_mass_kg / n);
  }
  m.point_damping = o.point_damping_per_s * m.mass;

  auto add = [&](std::initializer_list<std::pair<int, double>> stencil, const Vec3& offset,
                 SpringFamily fam, const FamilyParameters& p, double scale) {
    m.springs.push_back(make_spring(stencil, offset, fam, p, x0, scale));
  };
  for (const auto& e : topo.edges)
    add({{e[0], 1.0}, {e[1], -1.0}}, Vec3::Zero(), SpringFamily::Structural, o.structural, 1.0);
  for (int a = 0; a < n; ++a) {
    const auto& ring = topo.one_ring[a];
    const int val = static_cast<int>(ring.size());
    if (val < 4) continue;
    const bool even = val % 2 == 0;
    const int pairs = even ? val / 2 : val;
    const int offset = even ? val / 2 : (val - 1) / 2;
    for (int k = 0; k < pairs; ++k)
      add({{a, 1.0}, {ring[k], -0.5}, {ring[(k + offset) % val], -0.5}}, Vec3::Zero(),
          SpringFamily::Angular, o.angular, even ? 1.0 : 0.5);
  }
  for (int i = 0; i < n; ++i)
    add({{i, 1.0}}, -x0.segment<3>(3 * i), SpringFamily::Return, o.return_springs, 1.0);
  m.families[static_cast<int>(SpringFamily::Structural)] = o.structural;
  m.families[static_cast<int>(SpringFamily::Angular)] = o.angular;
  m.families[static_cast<int>(SpringFamily::Return)] = o.return_springs;
  require_valid_model(m, "surface model");
  return m;
}

TriMesh surface_mesh_mm(const SpringModel& model, const Eigen::VectorXd& x) {
  TriMesh t;
  t.vertices.resize(model.surface_points);
  for (int i = 0; i < model.surface_points; ++i) t.vertices[i] = 1e3 * x.segment<3>(3 * i);
  t.faces = model.surface_faces;
  return t;
}

}  // namespace medspring
