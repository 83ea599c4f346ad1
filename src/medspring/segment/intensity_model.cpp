#include "medspring/segment/intensity_model.hpp"

#include <algorithm>
#include <cmath>

namespace medspring {

namespace {

// A kernel density estimate on a regular grid.
struct Density {
  double lo = 0, width = 1, bandwidth = 1;
  std::vector<double> values;
  double at(double x) const {
    const int b = static_cast<int>(std::lround((x - lo) / width));
    return b >= 0 && b < static_cast<int>(values.size()) ? values[b] : 0.0;
  }
  double x(int b) const { return lo + b * width; }
};

double silverman(std::vector<float> v) {
  std::sort(v.begin(), v.end());
  const double n = static_cast<double>(v.size());
  double mean = 0, sq = 0;
  for (float x : v) mean += x;
  mean /= n;
  for (float x : v) sq += (x - mean) * (x - mean);
  const double sd = std::sqrt(sq / n);
  const double iqr =
      v[static_cast<size_t>(0.75 * (n - 1))] - v[static_cast<size_t>(0.25 * (n - 1))];
  const double spread = iqr > 0 ? std::min(sd, iqr / 1.34) : sd;
  return std::max(0.9 * spread * std::pow(n, -0.2), (v.back() - v.front()) * 1e-3);
}

Density estimate(const std::vector<float>& v, double h) {
  Density d;
  const auto [mn, mx] = std::minmax_element(v.begin(), v.end());
  d.bandwidth = h;
  d.lo = *mn - 3 * h;
  const double hi = *mx + 3 * h;
  const int bins = std::clamp(static_cast<int>((hi - d.lo) / (h / 4.0)) + 1, 2, 20000);
  d.width = (hi - d.lo) / (bins - 1);
  std::vector<double> hist(bins, 0.0);
  for (float x : v)
    hist[std::clamp(static_cast<int>(std::lround((x - d.lo) / d.width)), 0, bins - 1)] += 1;
  const int r = static_cast<int>(std::ceil(3 * h / d.width));
  std::vector<double> kernel(2 * r + 1);
  for (int t = -r; t <= r; ++t)
    kernel[t + r] = std::exp(-0.5 * (t * d.width / h) * (t * d.width / h));
  d.values.assign(bins, 0.0);
  for (int b = 0; b < bins; ++b) {
    if (hist[b] == 0) continue;
    for (int t = -r; t <= r; ++t)
      if (b + t >= 0 && b + t < bins) d.values[b + t] += hist[b] * kernel[t + r];
  }
  return d;
}

}  // namespace

IntensityModel density_mode(const std::vector<float>& values, double bandwidth, double tolerance) {
  IntensityModel m;
  m.tolerance = tolerance;
  if (values.empty()) return m;
  const auto [mn, mx] = std::minmax_element(values.begin(), values.end());
  if (*mx - *mn < 1e-6) {
    m.mean = *mn;
    m.sigma = 1e-3 * std::max(1.0, std::abs(m.mean));
  } else {
    const double h = bandwidth > 0 ? bandwidth : silverman(values);
    const Density d = estimate(values, h);
    const int peak =
        static_cast<int>(std::max_element(d.values.begin(), d.values.end()) - d.values.begin());
    const double half = 0.5 * d.values[peak];
    int left = peak, right = peak;
    while (left > 0 && d.values[left] > half) --left;
    while (right < static_cast<int>(d.values.size()) - 1 && d.values[right] > half) ++right;
    const double hw = std::min(peak - left, right - peak) * d.width;
    m.mean = d.x(peak);
    // The kernel widens the peak: remove its variance from the half width's.
    const double s_obs = std::max(hw, d.width) / 1.1774;
    m.sigma = std::sqrt(std::max(s_obs * s_obs - h * h, 0.25 * s_obs * s_obs));
  }
  m.lower = m.mean - tolerance * m.sigma;
  m.upper = m.mean + tolerance * m.sigma;
  return m;
}

std::vector<float> sample_ball(const ImageF& image, const Vec3& center_lps, double radius_mm) {
  const ImageGeometry& g = image.geometry;
  const Vec3 c = g.lps_to_index(center_lps);
  std::vector<float> out;
  Vec3i lo, hi;
  for (int a = 0; a < 3; ++a) {
    const double r = radius_mm / g.spacing_mm[a] + 1;
    lo[a] = std::max(0, static_cast<int>(std::floor(c[a] - r)));
    hi[a] = std::min(g.size[a] - 1, static_cast<int>(std::ceil(c[a] + r)));
  }
  for (int k = lo.z(); k <= hi.z(); ++k)
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int i = lo.x(); i <= hi.x(); ++i)
        if ((g.index_to_lps(Vec3(i, j, k)) - center_lps).norm() <= radius_mm)
          out.push_back(image.at(i, j, k));
  return out;
}

std::vector<float> sample_mask(const ImageF& image, const Mask& mask) {
  std::vector<float> out;
  for (size_t i = 0; i < mask.data.size(); ++i)
    if (mask.data[i]) out.push_back(image.data[i]);
  return out;
}

}  // namespace medspring
