#include "medspring/mesh/topology.hpp"

#include <algorithm>
#include <numeric>
#include <unordered_map>

namespace medspring {

namespace {

std::uint64_t edge_key(int a, int b) {
  if (a > b) std::swap(a, b);
  return (static_cast<std::uint64_t>(a) << 32) | static_cast<std::uint32_t>(b);
}

// Orders the ring of v by walking its faces: in a ccw face (v, a, b), b follows a.
// Returns false if the faces do not form a single closed fan.
bool order_ring(const TriMesh& mesh, int v, const std::vector<int>& faces, std::vector<int>& ring) {
  ring.clear();
  if (faces.empty()) return false;
  std::unordered_map<int, int> next;  // a -> b
  next.reserve(faces.size() * 2);
  for (int f : faces) {
    const Face& t = mesh.faces[f];
    const int k = t[0] == v ? 0 : t[1] == v ? 1 : 2;
    const int a = t[(k + 1) % 3], b = t[(k + 2) % 3];
    if (!next.emplace(a, b).second) return false;  // a repeated: not a simple fan
  }
  int start = next.begin()->first, cur = start;
  do {
    ring.push_back(cur);
    auto it = next.find(cur);
    if (it == next.end()) return false;  // open fan (boundary)
    cur = it->second;
    if (ring.size() > faces.size()) return false;
  } while (cur != start);
  return ring.size() == faces.size();
}

}  // namespace

MeshTopology build_topology(const TriMesh& mesh) {
  MeshTopology topo;
  const int nv = mesh.num_vertices();
  topo.vertex_faces.assign(nv, {});
  std::unordered_map<std::uint64_t, int> edge_index;
  edge_index.reserve(mesh.faces.size() * 2);
  std::vector<int> face_count;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    const Face& t = mesh.faces[f];
    for (int k = 0; k < 3; ++k) {
      topo.vertex_faces[t[k]].push_back(f);
      const int a = t[k], b = t[(k + 1) % 3];
      auto [it, inserted] = edge_index.emplace(edge_key(a, b), static_cast<int>(topo.edges.size()));
      if (inserted) {
        topo.edges.push_back({std::min(a, b), std::max(a, b)});
        topo.edge_faces.push_back({f, -1});
        face_count.push_back(1);
      } else {
        const int e = it->second;
        if (face_count[e] == 1) topo.edge_faces[e][1] = f;
        if (++face_count[e] == 3) topo.nonmanifold_edges.push_back(e);
      }
    }
  }
  topo.one_ring.assign(nv, {});
  topo.ring_ordered.assign(nv, false);
  for (int v = 0; v < nv; ++v) {
    std::vector<int> ring;
    if (order_ring(mesh, v, topo.vertex_faces[v], ring)) {
      topo.one_ring[v] = std::move(ring);
      topo.ring_ordered[v] = true;
    } else {
      // Unordered: collect the distinct neighbours.
      auto& r = topo.one_ring[v];
      for (int f : topo.vertex_faces[v])
        for (int u : mesh.faces[f])
          if (u != v && std::find(r.begin(), r.end(), u) == r.end()) r.push_back(u);
    }
  }
  return topo;
}

int count_valence(const MeshTopology& topo, int valence) {
  return static_cast<int>(std::count_if(
      topo.one_ring.begin(), topo.one_ring.end(),
      [&](const std::vector<int>& r) { return static_cast<int>(r.size()) == valence; }));
}

TopologyReport check_topology(const TriMesh& mesh) {
  TopologyReport r;
  r.vertices = mesh.num_vertices();
  r.faces = mesh.num_faces();
  const MeshTopology topo = build_topology(mesh);
  r.edges = static_cast<int>(topo.edges.size());
  r.nonmanifold_edges = static_cast<int>(topo.nonmanifold_edges.size());
  for (const auto& ef : topo.edge_faces)
    if (ef[1] < 0) ++r.boundary_edges;

  // Orientation: the two faces of an interior edge must traverse it in opposite directions.
  for (size_t e = 0; e < topo.edges.size(); ++e) {
    const auto [f0, f1] = topo.edge_faces[e];
    if (f1 < 0) continue;
    const int a = topo.edges[e][0], b = topo.edges[e][1];
    auto forward = [&](int f) {
      const Face& t = mesh.faces[f];
      for (int k = 0; k < 3; ++k)
        if (t[k] == a && t[(k + 1) % 3] == b) return true;
      return false;
    };
    if (forward(f0) == forward(f1)) ++r.misoriented_edges;
  }

  std::vector<int> boundary_degree(r.vertices, 0);
  for (size_t e = 0; e < topo.edges.size(); ++e)
    if (topo.edge_faces[e][1] < 0) {
      ++boundary_degree[topo.edges[e][0]];
      ++boundary_degree[topo.edges[e][1]];
    }
  int used = 0;
  for (int v = 0; v < r.vertices; ++v) {
    if (topo.vertex_faces[v].empty()) {
      ++r.isolated_vertices;
      continue;
    }
    ++used;
    // Interior vertices need one closed fan; boundary vertices one open fan (two boundary
    // edges, one more neighbour than faces).
    const bool fan =
        boundary_degree[v] == 0
            ? topo.ring_ordered[v]
            : boundary_degree[v] == 2 && topo.one_ring[v].size() == topo.vertex_faces[v].size() + 1;
    if (!fan) ++r.nonmanifold_vertices;
  }

  // Components by union-find over faces sharing a vertex.
  std::vector<int> parent(r.vertices);
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const Face& t : mesh.faces) {
    parent[find(t[1])] = find(t[0]);
    parent[find(t[2])] = find(t[0]);
  }
  for (int v = 0; v < r.vertices; ++v)
    if (!topo.vertex_faces[v].empty() && find(v) == v) ++r.components;

  r.euler_characteristic = used - r.edges + r.faces;
  r.closed = r.faces > 0 && r.boundary_edges == 0;
  r.manifold = r.nonmanifold_edges == 0 && r.nonmanifold_vertices == 0;
  r.oriented = r.misoriented_edges == 0;
  if (r.closed && r.manifold && r.oriented) {
    r.genus = (2 * r.components - r.euler_characteristic) / 2;
    r.outward = signed_volume(mesh) > 0;
  }
  return r;
}

std::string TopologyReport::problems() const {
  std::string s;
  auto add = [&](const std::string& p) { s += (s.empty() ? "" : "; ") + p; };
  if (faces == 0) add("no faces");
  if (boundary_edges) add(std::to_string(boundary_edges) + " boundary edges (not closed)");
  if (nonmanifold_edges) add(std::to_string(nonmanifold_edges) + " edges on 3 or more faces");
  if (nonmanifold_vertices) add(std::to_string(nonmanifold_vertices) + " non-manifold vertices");
  if (misoriented_edges)
    add(std::to_string(misoriented_edges) + " edges with inconsistent face orientation");
  if (closed && manifold && oriented && !outward) add("normals point inward");
  return s;
}

}  // namespace medspring
