#include "medspring/mesh/quality.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace medspring {

MeshQuality measure_quality(const TriMesh& mesh) {
  return measure_quality(mesh, build_topology(mesh));
}

MeshQuality measure_quality(const TriMesh& mesh, const MeshTopology& topo) {
  MeshQuality q;
  if (topo.edges.empty()) return q;
  double sum = 0, sum2 = 0;
  q.edge_min = std::numeric_limits<double>::max();
  for (const auto& e : topo.edges) {
    const double l = (mesh.vertices[e[0]] - mesh.vertices[e[1]]).norm();
    sum += l;
    sum2 += l * l;
    q.edge_min = std::min(q.edge_min, l);
    q.edge_max = std::max(q.edge_max, l);
  }
  const double n = static_cast<double>(topo.edges.size());
  q.edge_mean = sum / n;
  q.edge_cv = std::sqrt(std::max(0.0, sum2 / n - q.edge_mean * q.edge_mean)) / q.edge_mean;

  int used = 0, six = 0;
  q.valence_min = std::numeric_limits<int>::max();
  for (size_t v = 0; v < topo.one_ring.size(); ++v) {
    if (topo.vertex_faces[v].empty()) continue;
    const int val = static_cast<int>(topo.one_ring[v].size());
    ++used;
    six += val == 6;
    q.valence_min = std::min(q.valence_min, val);
    q.valence_max = std::max(q.valence_max, val);
  }
  q.valence6_fraction = used ? static_cast<double>(six) / used : 0;

  q.min_angle_deg = 180;
  double angle_sum = 0;
  for (const Face& t : mesh.faces) {
    double face_min = 180;
    for (int k = 0; k < 3; ++k) {
      const Vec3 u = mesh.vertices[t[(k + 1) % 3]] - mesh.vertices[t[k]];
      const Vec3 w = mesh.vertices[t[(k + 2) % 3]] - mesh.vertices[t[k]];
      const double a = std::atan2(u.cross(w).norm(), u.dot(w)) * 180.0 / M_PI;
      face_min = std::min(face_min, a);
    }
    q.min_angle_deg = std::min(q.min_angle_deg, face_min);
    angle_sum += face_min;
  }
  q.mean_min_angle_deg = mesh.faces.empty() ? 0 : angle_sum / mesh.faces.size();
  return q;
}

}  // namespace medspring
