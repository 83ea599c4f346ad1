#include "medspring/mesh/repair.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <map>
#include <numeric>
#include <queue>
#include <set>

#include "medspring/mesh/topology.hpp"

namespace medspring {

namespace {

// Vertices closer than this share of the bounding box's diagonal are one vertex: the rounding
// an exporter leaves on a seam, far below any feature a surface of an organ has.
constexpr double kWeldTolerance = 1e-7;

std::string at(const Vec3& p) {
  char b[96];
  std::snprintf(b, sizeof b, "(%.1f, %.1f, %.1f)", p.x(), p.y(), p.z());
  return b;
}

std::string edge_where(const TriMesh& m, int a, int b) {
  return "between vertices " + std::to_string(a) + " and " + std::to_string(b) + " at " +
         at(0.5 * (m.vertices[a] + m.vertices[b]));
}

bool traverses(const Face& f, int a, int b) {
  for (int k = 0; k < 3; ++k)
    if (f[k] == a && f[(k + 1) % 3] == b) return true;
  return false;
}

// The first vertex whose faces do not form one fan, as check_topology() counts them.
int first_nonmanifold_vertex(const MeshTopology& t) {
  std::vector<int> boundary_degree(t.vertex_faces.size(), 0);
  for (size_t e = 0; e < t.edges.size(); ++e)
    if (t.edge_faces[e][1] < 0) {
      ++boundary_degree[t.edges[e][0]];
      ++boundary_degree[t.edges[e][1]];
    }
  for (size_t v = 0; v < t.vertex_faces.size(); ++v) {
    if (t.vertex_faces[v].empty()) continue;
    const bool fan =
        boundary_degree[v] == 0
            ? t.ring_ordered[v]
            : boundary_degree[v] == 2 && t.one_ring[v].size() == t.vertex_faces[v].size() + 1;
    if (!fan) return static_cast<int>(v);
  }
  return -1;
}

int first_misoriented_edge(const TriMesh& mesh, const MeshTopology& t) {
  for (size_t e = 0; e < t.edges.size(); ++e) {
    const auto [f0, f1] = t.edge_faces[e];
    if (f1 < 0) continue;
    const int a = t.edges[e][0], b = t.edges[e][1];
    if (traverses(mesh.faces[f0], a, b) == traverses(mesh.faces[f1], a, b))
      return static_cast<int>(e);
  }
  return -1;
}

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void join(int a, int b) { parent[find(a)] = find(b); }
};

std::array<int, 2> key(int a, int b) {
  return {std::min(a, b), std::max(a, b)};
}

int weld(TriMesh& m) {
  Vec3 lo, hi;
  bounding_box(m, lo, hi);
  const double tol = std::max(kWeldTolerance * (hi - lo).norm(), 1e-300);
  std::map<std::array<long long, 3>, int> index;
  std::vector<int> map(m.vertices.size());
  std::vector<Vec3> kept;
  for (size_t v = 0; v < m.vertices.size(); ++v) {
    const Vec3 q = (m.vertices[v] - lo) / tol;
    const std::array<long long, 3> k = {std::llround(q.x()), std::llround(q.y()),
                                        std::llround(q.z())};
    const auto [it, inserted] = index.emplace(k, static_cast<int>(kept.size()));
    if (inserted) kept.push_back(m.vertices[v]);
    map[v] = it->second;
  }
  for (Face& f : m.faces)
    for (int& v : f) v = map[v];
  const int welded = static_cast<int>(m.vertices.size() - kept.size());
  m.vertices = std::move(kept);
  return welded;
}

// Degenerate faces, repeats of a face, and faces that would put a third face on an edge.
int drop_bad_faces(TriMesh& m) {
  std::set<std::array<int, 3>> seen;
  std::map<std::array<int, 2>, int> on_edge;
  std::vector<Face> kept;
  for (const Face& f : m.faces) {
    if (f[0] == f[1] || f[1] == f[2] || f[0] == f[2]) continue;
    std::array<int, 3> s = {f[0], f[1], f[2]};
    std::sort(s.begin(), s.end());
    if (!seen.insert(s).second) continue;
    bool full = false;
    for (int k = 0; k < 3; ++k) full |= on_edge[key(f[k], f[(k + 1) % 3])] >= 2;
    if (full) continue;
    for (int k = 0; k < 3; ++k) ++on_edge[key(f[k], f[(k + 1) % 3])];
    kept.push_back(f);
  }
  const int dropped = static_cast<int>(m.faces.size() - kept.size());
  m.faces = std::move(kept);
  return dropped;
}

// A vertex where two cones of faces touch (a bow tie) gets a copy for each cone but the first.
int split_fans(TriMesh& m) {
  std::vector<std::vector<int>> faces_of(m.vertices.size());
  for (int f = 0; f < m.num_faces(); ++f)
    for (int v : m.faces[f]) faces_of[v].push_back(f);
  int split = 0;
  const int nv = m.num_vertices();
  for (int v = 0; v < nv; ++v) {
    const std::vector<int>& around = faces_of[v];
    UnionFind fans(static_cast<int>(around.size()));
    std::map<int, int> first_with;  // other vertex of an edge at v -> local face
    for (int i = 0; i < static_cast<int>(around.size()); ++i)
      for (int u : m.faces[around[i]]) {
        if (u == v) continue;
        const auto [it, inserted] = first_with.emplace(u, i);
        if (!inserted) fans.join(i, it->second);
      }
    std::map<int, int> copy_of_fan;
    for (int i = 0; i < static_cast<int>(around.size()); ++i) {
      const int root = fans.find(i);
      if (root == fans.find(0)) continue;
      auto [it, inserted] = copy_of_fan.emplace(root, m.num_vertices());
      if (inserted) {
        m.vertices.push_back(m.vertices[v]);
        ++split;
      }
      for (int& w : m.faces[around[i]])
        if (w == v) w = it->second;
    }
  }
  return split;
}

int keep_largest_piece(TriMesh& m) {
  UnionFind pieces(m.num_vertices());
  for (const Face& f : m.faces) {
    pieces.join(f[0], f[1]);
    pieces.join(f[0], f[2]);
  }
  std::map<int, int> size;
  for (const Face& f : m.faces) ++size[pieces.find(f[0])];
  if (size.size() <= 1) return 0;
  const int largest = std::max_element(size.begin(), size.end(), [](auto& a, auto& b) {
                        return a.second < b.second;
                      })->first;
  std::vector<Face> kept;
  for (const Face& f : m.faces)
    if (pieces.find(f[0]) == largest) kept.push_back(f);
  m.faces = std::move(kept);
  return static_cast<int>(size.size()) - 1;
}

// Turns faces to agree with their neighbours, breadth first from each piece's first face.
int orient(TriMesh& m) {
  std::map<std::array<int, 2>, std::vector<int>> faces_on;
  for (int f = 0; f < m.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) faces_on[key(m.faces[f][k], m.faces[f][(k + 1) % 3])].push_back(f);
  std::vector<char> done(m.faces.size(), 0);
  int flipped = 0;
  for (int start = 0; start < m.num_faces(); ++start) {
    if (done[start]) continue;
    done[start] = 1;
    std::queue<int> queue;
    queue.push(start);
    while (!queue.empty()) {
      const Face f = m.faces[queue.front()];
      queue.pop();
      for (int k = 0; k < 3; ++k) {
        const int a = f[k], b = f[(k + 1) % 3];
        for (int g : faces_on[key(a, b)]) {
          if (done[g]) continue;
          done[g] = 1;
          if (traverses(m.faces[g], a, b)) {
            std::swap(m.faces[g][1], m.faces[g][2]);
            ++flipped;
          }
          queue.push(g);
        }
      }
    }
  }
  return flipped;
}

// Each loop of boundary edges becomes a fan around a new vertex at the loop's centroid (a
// triangle when the loop has three corners), traversing the loop against its faces.
int fill_holes(TriMesh& m) {
  std::set<std::pair<int, int>> directed;
  for (const Face& f : m.faces)
    for (int k = 0; k < 3; ++k) directed.emplace(f[k], f[(k + 1) % 3]);
  std::map<int, int> hole_next;
  for (const auto& [a, b] : directed)
    if (!directed.count({b, a})) hole_next[b] = a;
  int holes = 0;
  std::set<int> walked;
  for (const auto& [s, unused] : hole_next) {
    if (walked.count(s)) continue;
    std::vector<int> loop;
    for (int v = s; !walked.count(v) && hole_next.count(v); v = hole_next[v]) {
      walked.insert(v);
      loop.push_back(v);
    }
    if (loop.size() < 3) continue;
    ++holes;
    if (loop.size() == 3) {
      m.faces.push_back({loop[0], loop[1], loop[2]});
      continue;
    }
    Vec3 c = Vec3::Zero();
    for (int v : loop) c += m.vertices[v];
    const int centre = m.num_vertices();
    m.vertices.push_back(c / static_cast<double>(loop.size()));
    for (size_t k = 0; k < loop.size(); ++k)
      m.faces.push_back({loop[k], loop[(k + 1) % loop.size()], centre});
  }
  return holes;
}

void drop_unused_vertices(TriMesh& m) {
  std::vector<int> map(m.vertices.size(), -1);
  std::vector<Vec3> kept;
  for (Face& f : m.faces)
    for (int& v : f) {
      if (map[v] < 0) {
        map[v] = static_cast<int>(kept.size());
        kept.push_back(m.vertices[v]);
      }
      v = map[v];
    }
  m.vertices = std::move(kept);
}

}  // namespace

std::string describe_surface_defects(const TriMesh& mesh) {
  const TopologyReport r = check_topology(mesh);
  if (r.closed && r.manifold && r.oriented && r.outward) return "";
  const MeshTopology t = build_topology(mesh);
  std::string s;
  auto add = [&](const std::string& p) { s += (s.empty() ? "" : "; ") + p; };
  if (r.faces == 0) add("no faces");
  for (size_t e = 0; e < t.edges.size() && r.boundary_edges; ++e)
    if (t.edge_faces[e][1] < 0) {
      add(std::to_string(r.boundary_edges) + " boundary edges (not closed), the first " +
          edge_where(mesh, t.edges[e][0], t.edges[e][1]));
      break;
    }
  if (!t.nonmanifold_edges.empty()) {
    const auto& e = t.edges[t.nonmanifold_edges.front()];
    add(std::to_string(r.nonmanifold_edges) + " edges on 3 or more faces, the first " +
        edge_where(mesh, e[0], e[1]));
  }
  if (const int v = first_nonmanifold_vertex(t); v >= 0)
    add(std::to_string(r.nonmanifold_vertices) +
        " non-manifold vertices (their faces do not form one fan), the first vertex " +
        std::to_string(v) + " at " + at(mesh.vertices[v]));
  if (const int e = first_misoriented_edge(mesh, t); e >= 0)
    add(std::to_string(r.misoriented_edges) +
        " edges with inconsistent face orientation, the first " +
        edge_where(mesh, t.edges[e][0], t.edges[e][1]));
  if (r.closed && r.manifold && r.oriented && !r.outward) add("normals point inward");
  return s;
}

std::string RepairReport::summary() const {
  std::string s;
  auto add = [&](int n, const char* what) {
    if (n) s += (s.empty() ? "" : ", ") + std::to_string(n) + " " + what;
  };
  add(welded_vertices, "coincident vertices welded");
  add(dropped_faces, "degenerate, repeated or excess faces dropped");
  add(split_vertices, "vertices split where fans met");
  add(dropped_components, "smaller pieces dropped");
  add(flipped_faces, "faces turned to agree with their neighbours");
  add(filled_holes, "holes closed");
  if (turned_outward) s += std::string(s.empty() ? "" : ", ") + "turned outward";
  return s.empty() ? "nothing to repair" : s;
}

RepairReport repair_surface(TriMesh& mesh) {
  RepairReport r;
  r.welded_vertices = weld(mesh);
  r.dropped_faces = drop_bad_faces(mesh);
  r.split_vertices = split_fans(mesh);
  r.dropped_components = keep_largest_piece(mesh);
  r.flipped_faces = orient(mesh);
  r.filled_holes = fill_holes(mesh);
  drop_unused_vertices(mesh);
  if (!mesh.faces.empty() && signed_volume(mesh) < 0) {
    flip_orientation(mesh);
    r.turned_outward = true;
  }
  return r;
}

}  // namespace medspring
