#include "medspring/image/filters.hpp"

#include <algorithm>
#include <cmath>

namespace medspring {

namespace {

std::vector<float> gaussian_kernel(double sigma_vox) {
  const int r = std::max(1, static_cast<int>(std::ceil(3.0 * sigma_vox)));
  std::vector<float> k(2 * r + 1);
  double sum = 0;
  for (int i = -r; i <= r; ++i)
    sum += k[i + r] = static_cast<float>(std::exp(-0.5 * i * i / (sigma_vox * sigma_vox)));
  for (float& v : k) v = static_cast<float>(v / sum);
  return k;
}

// Convolves along `axis` over the box; voxels outside the box are left as they are.
void convolve_axis(const ImageF& in, ImageF& out, int axis, const std::vector<float>& kernel,
                   const Vec3i& lo, const Vec3i& hi) {
  const auto& n = in.geometry.size;
  const int r = static_cast<int>(kernel.size() / 2);
  const std::size_t stride = axis == 0   ? 1
                             : axis == 1 ? static_cast<std::size_t>(n[0])
                                         : static_cast<std::size_t>(n[0]) * n[1];
  std::vector<float> line;
  for (int k = lo.z(); k <= hi.z(); ++k)
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int i = lo.x(); i <= hi.x(); ++i) {
        const int c[3] = {i, j, k};
        const int pos = c[axis];
        const std::size_t base =
            in.geometry.linear(i, j, k) - static_cast<std::size_t>(pos) * stride;
        double acc = 0;
        for (int t = -r; t <= r; ++t) {
          const int q = std::clamp(pos + t, 0, n[axis] - 1);
          acc += kernel[t + r] * in.data[base + static_cast<std::size_t>(q) * stride];
        }
        out.data[in.geometry.linear(i, j, k)] = static_cast<float>(acc);
      }
}

}  // namespace

ImageF gaussian_smooth_box(const ImageF& image, double sigma_mm, const Vec3i& lo_in,
                           const Vec3i& hi_in) {
  const auto& n = image.geometry.size;
  Vec3i lo, hi;
  for (int a = 0; a < 3; ++a) {
    lo[a] = std::clamp(lo_in[a], 0, n[a] - 1);
    hi[a] = std::clamp(hi_in[a], 0, n[a] - 1);
  }
  ImageF a = image, b = image;
  ImageF* src = &a;
  ImageF* dst = &b;
  for (int axis = 0; axis < 3; ++axis) {
    const double s = sigma_mm / image.geometry.spacing_mm[axis];
    if (s < 0.1) continue;
    // Each pass must read a margin beyond the box so the next axis sees smoothed values.
    Vec3i plo = lo, phi = hi;
    for (int later = axis + 1; later < 3; ++later) {
      const int r = static_cast<int>(std::ceil(3.0 * sigma_mm / image.geometry.spacing_mm[later]));
      plo[later] = std::max(0, lo[later] - r);
      phi[later] = std::min(n[later] - 1, hi[later] + r);
    }
    convolve_axis(*src, *dst, axis, gaussian_kernel(s), plo, phi);
    std::swap(src, dst);
    *dst = *src;
  }
  return *src;
}

ImageF gaussian_smooth(const ImageF& image, double sigma_mm) {
  const auto& n = image.geometry.size;
  return gaussian_smooth_box(image, sigma_mm, Vec3i(0, 0, 0), Vec3i(n[0] - 1, n[1] - 1, n[2] - 1));
}

ImageF gradient_magnitude(const ImageF& image) {
  ImageF out(image.geometry, 0.f);
  const auto& n = image.geometry.size;
  const Mat3 A = image.geometry.index_to_lps_matrix();
  const Mat3 JinvT = A.inverse().transpose();  // grad_lps = A^{-T} grad_ijk
  for (int k = 0; k < n[2]; ++k)
    for (int j = 0; j < n[1]; ++j)
      for (int i = 0; i < n[0]; ++i) {
        auto d = [&](int a) {
          int c0[3] = {i, j, k}, c1[3] = {i, j, k};
          c0[a] = std::max(0, c0[a] - 1);
          c1[a] = std::min(n[a] - 1, c1[a] + 1);
          const double span = c1[a] - c0[a];
          return span > 0 ? (image.at(c1[0], c1[1], c1[2]) - image.at(c0[0], c0[1], c0[2])) / span
                          : 0.0;
        };
        const Vec3 g = JinvT * Vec3(d(0), d(1), d(2));
        out.at(i, j, k) = static_cast<float>(g.norm());
      }
  return out;
}

Vec3 sample_gradient(const ImageF& image, const Vec3& ijk) {
  // Central differences of the interpolant over one voxel.
  Vec3 g;
  for (int a = 0; a < 3; ++a) {
    Vec3 p = ijk, q = ijk;
    p[a] -= 0.5;
    q[a] += 0.5;
    g[a] = sample_trilinear(image, q) - sample_trilinear(image, p);
  }
  return image.geometry.index_to_lps_matrix().inverse().transpose() * g;
}

}  // namespace medspring
