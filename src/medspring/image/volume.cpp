#include "medspring/image/volume.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace medspring {

Vec3 ImageGeometry::lps_to_index(const Vec3& lps) const {
  return index_to_lps_matrix().inverse() * (lps - origin_mm);
}

bool ImageGeometry::contains_index(const Vec3& ijk) const {
  for (int a = 0; a < 3; ++a)
    if (!(ijk[a] >= -0.5 && ijk[a] <= size[a] - 0.5)) return false;
  return true;
}

bool ImageGeometry::same_grid(const ImageGeometry& o, double tol) const {
  return size == o.size && (spacing_mm - o.spacing_mm).cwiseAbs().maxCoeff() <= tol &&
         (origin_mm - o.origin_mm).cwiseAbs().maxCoeff() <= tol &&
         (direction - o.direction).cwiseAbs().maxCoeff() <= 1e-4;
}

std::string ImageGeometry::describe() const {
  std::ostringstream s;
  s << size[0] << "x" << size[1] << "x" << size[2] << " voxels of " << spacing_mm.x() << "x"
    << spacing_mm.y() << "x" << spacing_mm.z() << " mm";
  return s.str();
}

namespace {

template <class T>
float trilinear(const Volume<T>& v, const Vec3& ijk) {
  const auto& n = v.geometry.size;
  double c[3];
  int i0[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    c[a] = std::clamp(ijk[a], 0.0, static_cast<double>(n[a] - 1));
    i0[a] = std::min(static_cast<int>(c[a]), std::max(n[a] - 2, 0));
    f[a] = c[a] - i0[a];
  }
  const int i1 = std::min(i0[0] + 1, n[0] - 1), j1 = std::min(i0[1] + 1, n[1] - 1),
            k1 = std::min(i0[2] + 1, n[2] - 1);
  auto at = [&](int i, int j, int k) { return static_cast<double>(v.at(i, j, k)); };
  const double c00 = at(i0[0], i0[1], i0[2]) * (1 - f[0]) + at(i1, i0[1], i0[2]) * f[0];
  const double c10 = at(i0[0], j1, i0[2]) * (1 - f[0]) + at(i1, j1, i0[2]) * f[0];
  const double c01 = at(i0[0], i0[1], k1) * (1 - f[0]) + at(i1, i0[1], k1) * f[0];
  const double c11 = at(i0[0], j1, k1) * (1 - f[0]) + at(i1, j1, k1) * f[0];
  const double c0 = c00 * (1 - f[1]) + c10 * f[1];
  const double c1 = c01 * (1 - f[1]) + c11 * f[1];
  return static_cast<float>(c0 * (1 - f[2]) + c1 * f[2]);
}

}  // namespace

float sample_trilinear(const ImageF& image, const Vec3& ijk) {
  return trilinear(image, ijk);
}
float sample_trilinear(const Mask& mask, const Vec3& ijk) {
  return trilinear(mask, ijk);
}

}  // namespace medspring
