#include "medspring/segment/mesh_to_mask.hpp"

#include <algorithm>
#include <cmath>

namespace medspring {

Mask mesh_to_mask(const TriMesh& mesh, const ImageGeometry& grid) {
  Mask mask(grid, 0);
  const auto& n = grid.size;
  std::vector<Vec3> q(mesh.vertices.size());
  for (size_t v = 0; v < q.size(); ++v) q[v] = grid.lps_to_index(mesh.vertices[v]);
  // Rays at (j + dj, k + dk): a tiny irrational offset keeps them off vertices and edges.
  const double dj = 1.37e-6, dk = 2.71e-6;
  std::vector<std::vector<std::pair<double, int>>> rows(static_cast<size_t>(n[1]) * n[2]);
  for (const Face& f : mesh.faces) {
    const Vec3 &a = q[f[0]], &b = q[f[1]], &c = q[f[2]];
    const double det = (b.y() - a.y()) * (c.z() - a.z()) - (c.y() - a.y()) * (b.z() - a.z());
    if (det == 0) continue;  // parallel to the rays
    const int j0 = std::max(0, static_cast<int>(std::ceil(std::min({a.y(), b.y(), c.y()}) - dj)));
    const int j1 =
        std::min(n[1] - 1, static_cast<int>(std::floor(std::max({a.y(), b.y(), c.y()}) - dj)));
    const int k0 = std::max(0, static_cast<int>(std::ceil(std::min({a.z(), b.z(), c.z()}) - dk)));
    const int k1 =
        std::min(n[2] - 1, static_cast<int>(std::floor(std::max({a.z(), b.z(), c.z()}) - dk)));
    const int sign = det > 0 ? 1 : -1;
    for (int k = k0; k <= k1; ++k)
      for (int j = j0; j <= j1; ++j) {
        const double y = j + dj, z = k + dk;
        // Barycentric coordinates of (y, z) in the projected triangle.
        const double u = ((y - a.y()) * (c.z() - a.z()) - (c.y() - a.y()) * (z - a.z())) / det;
        const double v = ((b.y() - a.y()) * (z - a.z()) - (y - a.y()) * (b.z() - a.z())) / det;
        if (u < 0 || v < 0 || u + v > 1) continue;
        const double x = a.x() + u * (b.x() - a.x()) + v * (c.x() - a.x());
        rows[static_cast<size_t>(k) * n[1] + j].emplace_back(x, sign);
      }
  }
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j) {
      auto& row = rows[static_cast<size_t>(k) * n[1] + j];
      if (row.empty()) continue;
      std::sort(row.begin(), row.end());
      int winding = 0;
      for (size_t c = 0; c + 1 < row.size(); ++c) {
        winding += row[c].second;
        if (winding == 0) continue;
        const int i0 = std::max(0, static_cast<int>(std::ceil(row[c].first)));
        const int i1 = std::min(n[0] - 1, static_cast<int>(std::floor(row[c + 1].first)));
        for (int i = i0; i <= i1; ++i) mask.at(i, j, k) = 1;
      }
    }
  return mask;
}

}  // namespace medspring
