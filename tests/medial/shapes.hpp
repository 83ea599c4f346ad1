#pragma once
// Synthetic masks for the medial tests: shapes whose skeletons are known.

#include <functional>

#include "medspring/image/volume.hpp"

namespace medspring::test {

/// A mask on a grid of `spacing` mm covering [lo, hi] (LPS mm), set where inside(p) holds.
inline Mask shape_mask(const Vec3& lo, const Vec3& hi, const Vec3& spacing,
                       const std::function<bool(const Vec3&)>& inside) {
  ImageGeometry g;
  for (int a = 0; a < 3; ++a)
    g.size[a] = static_cast<int>(std::ceil((hi[a] - lo[a]) / spacing[a])) + 1;
  g.spacing_mm = spacing;
  g.origin_mm = lo;
  Mask m(g, 0);
  for (int k = 0; k < g.size[2]; ++k)
    for (int j = 0; j < g.size[1]; ++j)
      for (int i = 0; i < g.size[0]; ++i) m.at(i, j, k) = inside(g.index_to_lps(Vec3(i, j, k)));
  return m;
}

/// Distance from p to segment [a, b].
inline double segment_distance(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.squaredNorm(), 0.0, 1.0);
  return (p - (a + t * ab)).norm();
}

}  // namespace medspring::test
