#include "medspring/mesh/icosphere.hpp"

#include <cmath>
#include <unordered_map>

#include "medspring/core/error.hpp"

namespace medspring {

TriMesh make_icosphere(int subdivisions, double radius, const Vec3& center) {
  MEDSPRING_ASSERT(subdivisions >= 0 && subdivisions <= 9, "icosphere subdivisions out of range");
  const double t = (1.0 + std::sqrt(5.0)) / 2.0;
  TriMesh m;
  m.vertices = {{-1, t, 0},  {1, t, 0},  {-1, -t, 0}, {1, -t, 0}, {0, -1, t},  {0, 1, t},
                {0, -1, -t}, {0, 1, -t}, {t, 0, -1},  {t, 0, 1},  {-t, 0, -1}, {-t, 0, 1}};
  for (auto& v : m.vertices) v.normalize();
  m.faces = {{0, 11, 5},  {0, 5, 1},  {0, 1, 7},  {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
             {11, 10, 2}, {10, 7, 6}, {7, 1, 8},  {3, 9, 4},  {3, 4, 2},   {3, 2, 6}, {3, 6, 8},
             {3, 8, 9},   {4, 9, 5},  {2, 4, 11}, {6, 2, 10}, {8, 6, 7},   {9, 8, 1}};
  for (int s = 0; s < subdivisions; ++s) {
    std::unordered_map<std::uint64_t, int> midpoint;
    auto mid = [&](int a, int b) {
      const std::uint64_t key = (static_cast<std::uint64_t>(std::min(a, b)) << 32) | std::max(a, b);
      auto it = midpoint.find(key);
      if (it != midpoint.end()) return it->second;
      m.vertices.push_back((m.vertices[a] + m.vertices[b]).normalized());
      const int id = m.num_vertices() - 1;
      midpoint.emplace(key, id);
      return id;
    };
    std::vector<Face> faces;
    faces.reserve(m.faces.size() * 4);
    for (const Face& f : m.faces) {
      const int ab = mid(f[0], f[1]), bc = mid(f[1], f[2]), ca = mid(f[2], f[0]);
      faces.push_back({f[0], ab, ca});
      faces.push_back({f[1], bc, ab});
      faces.push_back({f[2], ca, bc});
      faces.push_back({ab, bc, ca});
    }
    m.faces = std::move(faces);
  }
  for (auto& v : m.vertices) v = center + radius * v;
  return m;
}

int icosphere_level_for_edge(double radius, double edge_length, int max_level) {
  // Mean edge length of the unit icosphere per level, measured: projecting the midpoints onto
  // the sphere makes edges longer than a plain halving would.
  static const double kMeanEdge[] = {1.0515,   0.58231,  0.29930,  0.15070,
                                     0.075499, 0.037768, 0.018886, 0.0094432};
  int level = 0;
  while (level < max_level && level < 7 && kMeanEdge[level] * radius > edge_length) ++level;
  return level;
}

}  // namespace medspring
