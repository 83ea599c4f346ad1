#include "medspring/image/slice_render.hpp"

#include <algorithm>
#include <cmath>

namespace medspring {

namespace {

// One slice through `c` spanned by LPS unit vectors eu (rightward) and ev (downward).
RgbImage render_plane(const ImageF& image, const Vec3& c, const Vec3& eu, const Vec3& ev,
                      double pixel, int w, int h, const std::vector<SliceOutline>& outlines,
                      const SliceRenderOptions& o) {
  RgbImage out(w, h, 0);
  const ImageGeometry& g = image.geometry;
  std::vector<std::vector<std::uint8_t>> inside(
      outlines.size(), std::vector<std::uint8_t>(static_cast<size_t>(w) * h, 0));
  const double lo = o.window_center - 0.5 * o.window_width;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const Vec3 p = c + (x - 0.5 * w) * pixel * eu + (y - 0.5 * h) * pixel * ev;
      const Vec3 ijk = g.lps_to_index(p);
      if (!g.contains_index(ijk)) continue;
      const double v = sample_trilinear(image, ijk);
      const auto grey =
          static_cast<std::uint8_t>(std::clamp((v - lo) / o.window_width * 255.0, 0.0, 255.0));
      out.set(x, y, grey, grey, grey);
      const Vec3i n(static_cast<int>(std::lround(ijk.x())), static_cast<int>(std::lround(ijk.y())),
                    static_cast<int>(std::lround(ijk.z())));
      for (size_t m = 0; m < outlines.size(); ++m) {
        const Mask& mask = *outlines[m].mask;
        if (n.x() >= 0 && n.y() >= 0 && n.z() >= 0 && n.x() < g.size[0] && n.y() < g.size[1] &&
            n.z() < g.size[2])
          inside[m][static_cast<size_t>(y) * w + x] = mask.at(n.x(), n.y(), n.z()) != 0;
      }
    }
  for (size_t m = 0; m < outlines.size(); ++m)
    for (int y = 1; y + 1 < h; ++y)
      for (int x = 1; x + 1 < w; ++x) {
        const auto& in = inside[m];
        const size_t i = static_cast<size_t>(y) * w + x;
        if (in[i] && (!in[i - 1] || !in[i + 1] || !in[i - w] || !in[i + w]))
          out.set(x, y, outlines[m].r, outlines[m].g, outlines[m].b);
      }
  return out;
}

}  // namespace

RgbImage render_orthogonal_slices(const ImageF& image, const Vec3& center,
                                  const std::vector<SliceOutline>& outlines,
                                  const SliceRenderOptions& o) {
  const ImageGeometry& g = image.geometry;
  const double pixel = o.pixel_mm > 0 ? o.pixel_mm : g.spacing_mm.minCoeff() / 3.0;
  // The volume's extent along each LPS axis, for a field of view that holds all of it.
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (int corner = 0; corner < 8; ++corner) {
    const Vec3 ijk((corner & 1) ? g.size[0] - 1 : 0, (corner & 2) ? g.size[1] - 1 : 0,
                   (corner & 4) ? g.size[2] - 1 : 0);
    const Vec3 p = g.index_to_lps(ijk);
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const Vec3 extent = o.field_mm > 0 ? Vec3::Constant(o.field_mm) : Vec3(hi - lo);
  auto px = [&](double mm) { return std::max(8, static_cast<int>(std::lround(mm / pixel))); };
  const Vec3 X(1, 0, 0), Y(0, 1, 0), Z(0, 0, 1);
  // Radiological views: LPS +x (patient left) to the image's right; +y (posterior) down in
  // the axial view; superior (+z) up in the coronal and sagittal views, anterior to the left.
  std::vector<RgbImage> views;
  views.push_back(
      render_plane(image, center, X, Y, pixel, px(extent.x()), px(extent.y()), outlines, o));
  views.push_back(
      render_plane(image, center, X, -Z, pixel, px(extent.x()), px(extent.z()), outlines, o));
  views.push_back(
      render_plane(image, center, Y, -Z, pixel, px(extent.y()), px(extent.z()), outlines, o));
  return hstack(views, 4, 32);
}

}  // namespace medspring
