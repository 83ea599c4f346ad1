#include "medspring/mesh/remesh.hpp"

#include <cmath>

#include "medspring/mesh/aabb_tree.hpp"
#include "medspring/mesh/halfedge_mesh.hpp"
#include "medspring/mesh/self_intersection.hpp"
#include "medspring/mesh/topology.hpp"

namespace medspring {

namespace {

// Split passes per round: each splits the edges it started with, and a few passes bring even
// a stretched mesh's longest edges under the bound.
constexpr int kSplitPasses = 6;
// Resampling to a vertex count corrects the edge length by the count it gave this many times,
// until the count is within this share of the one asked.
constexpr int kResampleAttempts = 4;
constexpr double kResampleCountTolerance = 0.03;

// Would collapsing h (from(h) into to(h), moved to p) keep every surviving face turned less than
// the limit and every new edge shorter than `max_edge`?
bool collapse_keeps_shape(const HalfEdgeMesh& m, int h, const Vec3& p, double max_edge,
                          double cos_limit) {
  const int a = m.from(h), b = m.to(h);
  for (int v : {a, b}) {
    int o = m.out(v);
    do {
      const int x = m.to(o), y = m.to(m.next(o));
      const bool removed = (x == a || x == b || y == a || y == b);
      if (!removed) {
        const Vec3& px = m.position(x);
        const Vec3& py = m.position(y);
        const Vec3 n0 = (px - m.position(v)).cross(py - m.position(v));
        const Vec3 n1 = (px - p).cross(py - p);
        const double d = n0.norm() * n1.norm();
        if (d <= 0 || n0.dot(n1) < cos_limit * d) return false;
        if ((px - p).norm() > max_edge) return false;
      }
      o = m.next(m.twin(o));
    } while (o != m.out(v));
  }
  return true;
}

int valence_cost(int valence) {
  return (valence - 6) * (valence - 6);
}

bool flip_improves(const HalfEdgeMesh& m, int e, double cos_limit) {
  const int h = 2 * e, t = h + 1;
  const int a = m.to(t), b = m.to(h), c = m.to(m.next(h)), d = m.to(m.next(t));
  const int va = m.valence(a), vb = m.valence(b), vc = m.valence(c), vd = m.valence(d);
  const int before = valence_cost(va) + valence_cost(vb) + valence_cost(vc) + valence_cost(vd);
  const int after =
      valence_cost(va - 1) + valence_cost(vb - 1) + valence_cost(vc + 1) + valence_cost(vd + 1);
  if (after >= before) return false;
  // The two faces must be nearly coplanar and the new ones must face the same way.
  const Vec3 &pa = m.position(a), &pb = m.position(b), &pc = m.position(c), &pd = m.position(d);
  const Vec3 n0 = (pb - pa).cross(pc - pa), n1 = (pa - pb).cross(pd - pb);
  const Vec3 m0 = (pa - pc).cross(pd - pc), m1 = (pb - pd).cross(pc - pd);
  const Vec3 navg = n0 + n1;
  auto agrees = [&](const Vec3& x, const Vec3& y) {
    const double d = x.norm() * y.norm();
    return d > 0 && x.dot(y) >= cos_limit * d;
  };
  return agrees(n0, n1) && agrees(m0, navg) && agrees(m1, navg);
}

void relax(HalfEdgeMesh& m, double weight, const std::function<Vec3(const Vec3&)>& project) {
  std::vector<Vec3> target(m.num_vertex_slots());
  std::vector<int> ring;
  for (int v = 0; v < m.num_vertex_slots(); ++v) {
    if (!m.vertex_alive(v)) continue;
    m.one_ring(v, ring);
    Vec3 c = Vec3::Zero();
    for (int u : ring) c += m.position(u);
    c /= static_cast<double>(ring.size());
    const Vec3 n = m.vertex_normal(v);
    const Vec3 d = c - m.position(v);
    target[v] = m.position(v) + weight * (d - n.dot(d) * n);
  }
  for (int v = 0; v < m.num_vertex_slots(); ++v)
    if (m.vertex_alive(v)) m.position(v) = project ? project(target[v]) : target[v];
}

}  // namespace

RemeshStats remesh_isotropic(TriMesh& mesh, const RemeshOptions& options) {
  RemeshStats stats;
  HalfEdgeMesh m(mesh);
  const double L = options.target_edge;
  const double high = options.split_above * L, low = options.collapse_below * L;
  const double cos_limit = std::cos(options.max_normal_turn_deg * M_PI / 180.0);
  for (int round = 0; round < options.rounds; ++round) {
    // Split long edges. Each pass looks only at the edges it started with: chasing the edges a
    // split creates would fan slivers around one vertex without end.
    for (int pass = 0; pass < kSplitPasses; ++pass) {
      const int edges = m.num_edge_slots();
      int splits = 0;
      for (int e = 0; e < edges; ++e)
        if (m.edge_alive(e) && m.edge_length(e) > high) {
          m.split(e);
          ++splits;
        }
      stats.splits += splits;
      if (splits == 0) break;
    }
    // Collapse short edges into the endpoint that keeps the shape best (midpoint placement).
    for (int e = 0; e < m.num_edge_slots(); ++e) {
      if (!m.edge_alive(e) || m.edge_length(e) >= low) continue;
      const Vec3 mid = 0.5 * (m.position(m.to(2 * e)) + m.position(m.to(2 * e + 1)));
      for (int h : {2 * e, 2 * e + 1}) {
        if (m.can_collapse(h) && collapse_keeps_shape(m, h, mid, high, cos_limit)) {
          m.collapse(h, mid);
          ++stats.collapses;
          break;
        }
      }
    }
    // Flip towards valence six.
    for (int e = 0; e < m.num_edge_slots(); ++e)
      if (m.edge_alive(e) && m.can_flip(e) && flip_improves(m, e, cos_limit)) {
        m.flip(e);
        ++stats.flips;
      }
    relax(m, options.relax_weight, options.project);
  }
  mesh = m.to_mesh();
  return stats;
}

double edge_for_vertex_count(double area, int vertices) {
  // A closed genus-0 triangulation with V vertices has 2V - 4 faces; equilateral faces of
  // side L have area sqrt(3)/4 L^2.
  const double faces = std::max(4.0, 2.0 * vertices - 4.0);
  return std::sqrt(4.0 * area / (std::sqrt(3.0) * faces));
}

RemeshStats resample_to_vertex_count(TriMesh& mesh, int vertices, int rounds) {
  const AabbTree surface(mesh);
  RemeshOptions o;
  o.target_edge = edge_for_vertex_count(surface_area(mesh), vertices);
  o.rounds = rounds;
  o.project = [&](const Vec3& p) { return surface.closest_point(p).point; };
  RemeshStats total;
  // Remeshing settles a little off the equilateral estimate; correct the edge length by the
  // count it gave (vertex count goes as 1 / L^2) and go again.
  for (int attempt = 0; attempt < kResampleAttempts; ++attempt) {
    const RemeshStats s = remesh_isotropic(mesh, o);
    total.splits += s.splits;
    total.collapses += s.collapses;
    total.flips += s.flips;
    const double ratio = static_cast<double>(mesh.num_vertices()) / vertices;
    if (std::abs(ratio - 1.0) < kResampleCountTolerance) break;
    o.target_edge *= std::sqrt(ratio);
    o.rounds = std::max(4, rounds / 2);
  }
  return total;
}

void relax_tangential(TriMesh& mesh, double weight) {
  HalfEdgeMesh m(mesh);
  relax(m, weight, {});
  mesh = m.to_mesh();
}

int untangle_self_intersections(TriMesh& mesh, int passes) {
  const MeshTopology topo = build_topology(mesh);
  for (int pass = 0; pass < passes; ++pass) {
    const auto hits = find_self_intersections(mesh);
    if (hits.empty()) return 0;
    std::vector<char> moving(mesh.vertices.size(), 0);
    for (const auto& [f, g] : hits)
      for (int face : {f, g})
        for (int v : mesh.faces[face]) {
          moving[v] = 1;
          for (int u : topo.one_ring[v]) moving[u] = 1;
        }
    std::vector<Vec3> next = mesh.vertices;
    for (size_t v = 0; v < mesh.vertices.size(); ++v) {
      if (!moving[v] || topo.one_ring[v].empty()) continue;
      Vec3 c = Vec3::Zero();
      for (int u : topo.one_ring[v]) c += mesh.vertices[u];
      next[v] = 0.5 * (mesh.vertices[v] + c / static_cast<double>(topo.one_ring[v].size()));
    }
    mesh.vertices = std::move(next);
  }
  return count_self_intersections(mesh);
}

}  // namespace medspring
