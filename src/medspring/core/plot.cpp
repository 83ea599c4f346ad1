#include "medspring/core/plot.hpp"

#include <algorithm>
#include <cmath>

namespace medspring {

namespace {

void line(RgbImage& img, int x0, int y0, int x1, int y1, const std::array<std::uint8_t, 3>& c) {
  // Bresenham, two pixels thick.
  const int dx = std::abs(x1 - x0), dy = -std::abs(y1 - y0), sx = x0 < x1 ? 1 : -1,
            sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  for (;;) {
    img.set(x0, y0, c[0], c[1], c[2]);
    img.set(x0 + 1, y0, c[0], c[1], c[2]);
    img.set(x0, y0 + 1, c[0], c[1], c[2]);
    if (x0 == x1 && y0 == y1) break;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      x0 += sx;
    }
    if (e2 <= dx) {
      err += dx;
      y0 += sy;
    }
  }
}

double nice_step(double span) {
  const double raw = span / 8;
  const double p = std::pow(10.0, std::floor(std::log10(raw)));
  for (double m : {1.0, 2.0, 5.0, 10.0})
    if (m * p >= raw) return m * p;
  return 10 * p;
}

}  // namespace

RgbImage plot_lines(const std::vector<PlotSeries>& series, const std::vector<PlotBand>& bands,
                    int width, int height, bool log_y) {
  RgbImage img(width, height, 255);
  auto fy = [&](double y) { return log_y ? std::log10(std::max(y, 1e-300)) : y; };
  double x_lo = 1e300, x_hi = -1e300, y_lo = 1e300, y_hi = -1e300;
  for (const auto& s : series)
    for (const auto& p : s.points) {
      x_lo = std::min(x_lo, p[0]);
      x_hi = std::max(x_hi, p[0]);
      y_lo = std::min(y_lo, fy(p[1]));
      y_hi = std::max(y_hi, fy(p[1]));
    }
  for (const auto& b : bands) {
    y_lo = std::min(y_lo, fy(b.lo));
    y_hi = std::max(y_hi, fy(b.hi));
  }
  if (x_lo > x_hi) return img;
  if (x_hi - x_lo < 1e-12) x_hi = x_lo + 1;
  if (y_hi - y_lo < 1e-12) y_hi = y_lo + 1;
  const double ym = 0.06 * (y_hi - y_lo);
  y_lo -= ym;
  y_hi += ym;
  const int left = 30, right = width - 12, top = 12, bottom = height - 24;
  auto px = [&](double x) {
    return left + static_cast<int>(std::lround((x - x_lo) / (x_hi - x_lo) * (right - left)));
  };
  auto py = [&](double y) {
    return bottom - static_cast<int>(std::lround((fy(y) - y_lo) / (y_hi - y_lo) * (bottom - top)));
  };
  auto py_raw = [&](double v) {
    return bottom - static_cast<int>(std::lround((v - y_lo) / (y_hi - y_lo) * (bottom - top)));
  };
  for (const auto& b : bands)
    for (int y = std::max(top, py(b.hi)); y <= std::min(bottom, py(b.lo)); ++y)
      for (int x = left; x <= right; ++x) img.set(x, y, b.color[0], b.color[1], b.color[2]);
  const std::array<std::uint8_t, 3> grid{225, 225, 225}, axis{80, 80, 80};
  const double xs = nice_step(x_hi - x_lo), ys = nice_step(y_hi - y_lo);
  for (double x = std::ceil(x_lo / xs) * xs; x <= x_hi; x += xs)
    for (int y = top; y <= bottom; y += 2) img.set(px(x), y, grid[0], grid[1], grid[2]);
  for (double v = std::ceil(y_lo / ys) * ys; v <= y_hi; v += ys)
    for (int x = left; x <= right; x += 2) img.set(x, py_raw(v), grid[0], grid[1], grid[2]);
  line(img, left, bottom, right, bottom, axis);
  line(img, left, top, left, bottom, axis);
  for (const auto& s : series) {
    for (size_t k = 1; k < s.points.size(); ++k)
      line(img, px(s.points[k - 1][0]), py(s.points[k - 1][1]), px(s.points[k][0]),
           py(s.points[k][1]), s.color);
    for (const auto& p : s.points)
      for (int dy = -3; dy <= 3; ++dy)
        for (int dx = -3; dx <= 3; ++dx)
          if (dx * dx + dy * dy <= 9)
            img.set(px(p[0]) + dx, py(p[1]) + dy, s.color[0], s.color[1], s.color[2]);
  }
  return img;
}

}  // namespace medspring
