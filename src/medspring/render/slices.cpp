#include "medspring/render/slices.hpp"

#include <algorithm>
#include <cmath>

namespace medspring {

namespace {

// The slice's in-plane axes: the volume's other two axes, in index order.
std::array<int, 2> in_plane(int axis) {
  if (axis == 0) return {1, 2};
  if (axis == 1) return {0, 2};
  return {0, 1};
}

}  // namespace

SceneImage volume_slice(const ImageF& ct, int axis, int at, double level, double width) {
  const auto& g = ct.geometry;
  axis = std::clamp(axis, 0, 2);
  at = std::clamp(at, 0, g.size[axis] - 1);
  const auto [a, b] = in_plane(axis);
  SceneImage im;
  im.width = g.size[a];
  im.height = g.size[b];
  im.rgb.resize(static_cast<size_t>(im.width) * im.height * 3);
  const double lo = level - 0.5 * width;
  for (int y = 0; y < im.height; ++y)
    for (int x = 0; x < im.width; ++x) {
      std::array<int, 3> ijk;
      ijk[axis] = at;
      ijk[a] = x;
      ijk[b] = y;
      const double t = std::clamp((ct.at(ijk[0], ijk[1], ijk[2]) - lo) / width, 0.0, 1.0);
      const auto grey = static_cast<std::uint8_t>(std::lround(255 * t));
      std::uint8_t* p = &im.rgb[(static_cast<size_t>(y) * im.width + x) * 3];
      p[0] = p[1] = p[2] = grey;
    }
  Vec3 corner = Vec3::Constant(-0.5);
  corner[axis] = at;
  Vec3 u = Vec3::Zero(), v = Vec3::Zero();
  u[a] = g.size[a];
  v[b] = g.size[b];
  const Mat3 m = g.index_to_lps_matrix();
  im.corner = g.index_to_lps(corner);
  im.u = m * u;
  im.v = m * v;
  return im;
}

void slice_plane(const ImageF& ct, int axis, int at, Vec3& point, Vec3& normal) {
  const auto& g = ct.geometry;
  axis = std::clamp(axis, 0, 2);
  Vec3 ijk = Vec3::Zero();
  ijk[axis] = std::clamp(at, 0, g.size[axis] - 1);
  point = g.index_to_lps(ijk);
  normal = g.direction.col(axis);
}

SceneLines plane_cut(const std::vector<Vec3>& x, const std::vector<Face>& faces, const Vec3& point,
                     const Vec3& normal) {
  SceneLines out;
  for (const Face& f : faces) {
    double d[3];
    for (int k = 0; k < 3; ++k) d[k] = (x[f[k]] - point).dot(normal);
    Vec3 ends[2];
    int found = 0;
    for (int k = 0; k < 3 && found < 2; ++k) {
      const int l = (k + 1) % 3;
      if ((d[k] < 0) != (d[l] < 0))
        ends[found++] = x[f[k]] + (d[k] / (d[k] - d[l])) * (x[f[l]] - x[f[k]]);
    }
    if (found == 2) {
      out.points.push_back(ends[0]);
      out.points.push_back(ends[1]);
    }
  }
  return out;
}

}  // namespace medspring
