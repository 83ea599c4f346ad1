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

namespace medspring {

namespace {

// A surface's own resolution is its edge length; the distance map the skeleton reads needs the
// organ's thinnest side resolved by this many voxels whatever the mesh's resolution.
constexpr double kVoxelsAcrossThinnestSide = 32;
// The skeleton works on a 1 to 2 mm grid: finer voxels than half a millimetre only cost memory,
// and coarser than a typical abdominal CT's 3 mm lose the organ's thin parts.
constexpr double kFinestVoxelMm = 0.5, kCoarsestVoxelMm = 3.0;
// A bound on memory (a byte per voxel for the mask, four for each distance map).
constexpr double kMostVoxels = 16e6;
// Background all round, so the mask's boundary never touches the grid's edge.
constexpr int kMarginVoxels = 3;

double mean_edge(const TriMesh& mesh) {
  double sum = 0;
  for (const Face& f : mesh.faces)
    for (int k = 0; k < 3; ++k) sum += (mesh.vertices[f[k]] - mesh.vertices[f[(k + 1) % 3]]).norm();
  return mesh.faces.empty() ? 0.0 : sum / (3.0 * mesh.faces.size());
}

}  // namespace

double surface_voxel_mm(const TriMesh& mesh) {
  Vec3 lo, hi;
  bounding_box(mesh, lo, hi);
  const Vec3 extent = hi - lo;
  double h = std::min(mean_edge(mesh), extent.minCoeff() / kVoxelsAcrossThinnestSide);
  h = std::clamp(h, kFinestVoxelMm, kCoarsestVoxelMm);
  // voxelise_surface()'s grid at h.
  auto voxels = [&](double h) {
    double n = 1;
    for (int a = 0; a < 3; ++a) n *= std::ceil(extent[a] / h) + 2 * kMarginVoxels + 1;
    return n;
  };
  if (voxels(h) > kMostVoxels) h *= std::cbrt(voxels(h) / kMostVoxels);
  while (voxels(h) > kMostVoxels) h *= 1.01;
  return h;
}

Mask voxelise_surface(const TriMesh& mesh, double voxel_mm) {
  Vec3 lo, hi;
  bounding_box(mesh, lo, hi);
  ImageGeometry g;
  g.spacing_mm = Vec3::Constant(voxel_mm);
  g.direction = Mat3::Identity();
  g.origin_mm = lo - Vec3::Constant(kMarginVoxels * voxel_mm);
  for (int a = 0; a < 3; ++a)
    g.size[a] = static_cast<int>(std::ceil((hi[a] - lo[a]) / voxel_mm)) + 2 * kMarginVoxels + 1;
  return mesh_to_mask(mesh, g);
}

}  // namespace medspring
