#include "medspring/image/distance_transform.hpp"

#include <cmath>
#include <limits>

namespace medspring {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// 1-D squared distance transform of f (sampled at spacing h) into d; v, z are scratch.
void edt_1d(const double* f, double* d, int n, double h, std::vector<int>& v,
            std::vector<double>& z) {
  v.resize(n);
  z.resize(n + 1);
  int k = -1;
  const double h2 = h * h;
  for (int q = 0; q < n; ++q) {
    if (f[q] == kInf) continue;
    if (k < 0) {
      k = 0;
      v[0] = q;
      z[0] = -kInf;
      z[1] = kInf;
      continue;
    }
    double s;
    while (true) {
      const int p = v[k];
      s = ((f[q] + h2 * q * q) - (f[p] + h2 * p * p)) / (2.0 * h2 * (q - p));
      if (s <= z[k] && k > 0)
        --k;  // z[0] is -inf, so k never goes below 0
      else
        break;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kInf;
  }
  if (k < 0) {
    for (int q = 0; q < n; ++q) d[q] = kInf;
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[j + 1] < q) ++j;
    const double dq = h * (q - v[j]);
    d[q] = dq * dq + f[v[j]];
  }
}

std::vector<double> squared_edt(const Mask& mask, std::uint8_t value) {
  const auto& n = mask.geometry.size;
  const auto& sp = mask.geometry.spacing_mm;
  std::vector<double> g(mask.data.size());
  for (size_t i = 0; i < g.size(); ++i) g[i] = mask.data[i] == value ? 0.0 : kInf;
  std::vector<double> f, d;
  std::vector<int> v;
  std::vector<double> z;
  const std::size_t stride[3] = {1, static_cast<std::size_t>(n[0]),
                                 static_cast<std::size_t>(n[0]) * n[1]};
  for (int axis = 0; axis < 3; ++axis) {
    const int a1 = (axis + 1) % 3, a2 = (axis + 2) % 3;
    f.resize(n[axis]);
    d.resize(n[axis]);
    for (int u = 0; u < n[a1]; ++u)
      for (int w = 0; w < n[a2]; ++w) {
        const std::size_t base = u * stride[a1] + w * stride[a2];
        for (int q = 0; q < n[axis]; ++q) f[q] = g[base + q * stride[axis]];
        edt_1d(f.data(), d.data(), n[axis], sp[axis], v, z);
        for (int q = 0; q < n[axis]; ++q) g[base + q * stride[axis]] = d[q];
      }
  }
  return g;
}

}  // namespace

ImageF distance_to_value(const Mask& mask, std::uint8_t value) {
  const std::vector<double> d2 = squared_edt(mask, value);
  ImageF out(mask.geometry);
  for (size_t i = 0; i < d2.size(); ++i) out.data[i] = static_cast<float>(std::sqrt(d2[i]));
  return out;
}

ImageF signed_distance(const Mask& mask) {
  Mask inside = mask;
  for (auto& v : inside.data) v = v ? 1 : 0;
  const std::vector<double> to_in = squared_edt(inside, 1), to_out = squared_edt(inside, 0);
  ImageF out(mask.geometry);
  for (size_t i = 0; i < out.data.size(); ++i)
    out.data[i] = inside.data[i] ? -static_cast<float>(std::sqrt(to_out[i]))
                                 : static_cast<float>(std::sqrt(to_in[i]));
  return out;
}

}  // namespace medspring
