#include "medspring/core/plot.hpp"

#include <plplot.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <mutex>

namespace medspring {

namespace {

// PLplot keeps its state in globals: one plot at a time.
std::mutex g_plplot;

// The first colour of PLplot's map 0 the plot sets for itself (0 to 3: background, axes, text).
constexpr int kFirstColor = 4;
// A filled circle in PLplot's Hershey font, the series' marker.
constexpr const char* kMarker = "#(840)";

struct Range {
  double x_lo = 1e300, x_hi = -1e300, y_lo = 1e300, y_hi = -1e300;
};

// The data's range (log10 of y when `log_y`), with a margin above and below.
Range data_range(const std::vector<PlotSeries>& series, const std::vector<PlotBand>& bands,
                 bool log_y) {
  auto fy = [&](double y) { return log_y ? std::log10(std::max(y, 1e-300)) : y; };
  Range r;
  for (const auto& s : series)
    for (const auto& p : s.points) {
      r.x_lo = std::min(r.x_lo, p[0]);
      r.x_hi = std::max(r.x_hi, p[0]);
      r.y_lo = std::min(r.y_lo, fy(p[1]));
      r.y_hi = std::max(r.y_hi, fy(p[1]));
    }
  for (const auto& b : bands) {
    r.y_lo = std::min(r.y_lo, fy(b.lo));
    r.y_hi = std::max(r.y_hi, fy(b.hi));
  }
  if (r.x_lo > r.x_hi) r = {0, 1, 0, 1};
  if (r.x_hi - r.x_lo < 1e-12) r.x_hi = r.x_lo + 1;
  if (r.y_hi - r.y_lo < 1e-12) r.y_hi = r.y_lo + 1;
  const double margin = 0.06 * (r.y_hi - r.y_lo);
  r.y_lo -= margin;
  r.y_hi += margin;
  return r;
}

void draw_bands(const std::vector<PlotBand>& bands, const Range& r, bool log_y) {
  auto fy = [&](double y) { return log_y ? std::log10(std::max(y, 1e-300)) : y; };
  for (size_t k = 0; k < bands.size(); ++k) {
    const PlotBand& b = bands[k];
    plscol0(kFirstColor + static_cast<int>(k), b.color[0], b.color[1], b.color[2]);
    plcol0(kFirstColor + static_cast<int>(k));
    PLFLT x[4] = {r.x_lo, r.x_hi, r.x_hi, r.x_lo}, y[4] = {fy(b.lo), fy(b.lo), fy(b.hi), fy(b.hi)};
    plfill(4, x, y);
  }
}

void draw_series(const std::vector<PlotSeries>& series, int first_color, bool log_y) {
  for (size_t k = 0; k < series.size(); ++k) {
    const PlotSeries& s = series[k];
    std::vector<PLFLT> x, y;
    for (const auto& p : s.points) {
      x.push_back(p[0]);
      y.push_back(log_y ? std::log10(std::max(p[1], 1e-300)) : p[1]);
    }
    plscol0(first_color + static_cast<int>(k), s.color[0], s.color[1], s.color[2]);
    plcol0(first_color + static_cast<int>(k));
    plwidth(2.0);
    plline(static_cast<PLINT>(x.size()), x.data(), y.data());
    plstring(static_cast<PLINT>(x.size()), x.data(), y.data(), kMarker);
  }
  plwidth(1.0);
}

// A log axis PLplot would number only at its decades: ticks and grid lines at 1, 2 and 5 of
// each decade instead, numbered plainly (the data are log10 of y).
void log_y_axis(const Range& r) {
  plcol0(2);
  for (int d = static_cast<int>(std::floor(r.y_lo)) - 1; d <= static_cast<int>(std::ceil(r.y_hi));
       ++d)
    for (double m : {1.0, 2.0, 5.0}) {
      const double v = std::log10(m) + d;
      if (v < r.y_lo || v > r.y_hi) continue;
      PLFLT x[2] = {r.x_lo, r.x_hi}, y[2] = {v, v};
      plcol0(2);
      plline(2, x, y);
      plcol0(1);
      char text[32];
      std::snprintf(text, sizeof text, "%g", m * std::pow(10.0, d));
      plmtex("lv", 0.8, (v - r.y_lo) / (r.y_hi - r.y_lo), 1.0, text);
    }
}

// The legend, beside the plot on its right: bands as colour boxes, series as line and marker.
// (The last thing drawn: it leaves the viewport set to its own.)
void draw_legend(const std::vector<PlotSeries>& series, const std::vector<PlotBand>& bands) {
  std::vector<PLINT> opt, colors, box_patterns, line_styles, symbol_numbers;
  std::vector<PLFLT> box_scales, box_widths, line_widths, symbol_scales;
  std::vector<const char*> text, symbols;
  for (size_t k = 0; k < bands.size(); ++k) {
    opt.push_back(PL_LEGEND_COLOR_BOX);
    colors.push_back(kFirstColor + static_cast<int>(k));
    text.push_back(bands[k].label.c_str());
  }
  for (size_t k = 0; k < series.size(); ++k) {
    opt.push_back(PL_LEGEND_LINE | PL_LEGEND_SYMBOL);
    colors.push_back(kFirstColor + static_cast<int>(bands.size() + k));
    text.push_back(series[k].label.c_str());
  }
  const size_t n = opt.size();
  if (n == 0) return;
  box_patterns.assign(n, 0);
  line_styles.assign(n, 1);
  symbol_numbers.assign(n, 1);
  box_scales.assign(n, 0.8);
  box_widths.assign(n, 1.0);
  line_widths.assign(n, 2.0);
  symbol_scales.assign(n, 1.0);
  symbols.assign(n, kMarker);
  std::vector<PLINT> text_colors(n, 1);
  PLFLT width = 0, height = 0;
  plscol0a(15, 255, 255, 255, 0.85);  // the legend's background, a little see-through
  // Its own viewport, right of the plot's, so it never covers the data.
  plvpor(0.62, 0.99, 0.13, 0.9);
  plwind(0, 1, 0, 1);
  pllegend(&width, &height, PL_LEGEND_BACKGROUND | PL_LEGEND_BOUNDING_BOX,
           PL_POSITION_INSIDE | PL_POSITION_LEFT | PL_POSITION_TOP, 0.0, 0.0, 0.08, 15, 1, 1, 0, 0,
           static_cast<PLINT>(n), opt.data(), 1.0, 0.8, 2.0, 0.0, text_colors.data(), text.data(),
           colors.data(), box_patterns.data(), box_scales.data(), box_widths.data(), colors.data(),
           line_styles.data(), line_widths.data(), colors.data(), symbol_scales.data(),
           symbol_numbers.data(), symbols.data());
}

}  // namespace

RgbImage plot_lines(const std::vector<PlotSeries>& series, const PlotText& text,
                    const std::vector<PlotBand>& bands, int width, int height, bool log_y) {
  RgbImage img(width, height, 255);
  const Range r = data_range(series, bands, log_y);
  std::lock_guard<std::mutex> lock(g_plplot);
  PLINT previous = 0, stream = 0;
  plgstrm(&previous);
  plmkstrm(&stream);
  plsdev("memcairo");
  plsmem(width, height, img.pixels.data());
  plscmap0n(kFirstColor + static_cast<int>(series.size() + bands.size()) + 16);
  plscol0(0, 255, 255, 255);  // background
  plscol0(1, 30, 30, 30);     // axes and text
  plscol0(2, 225, 225, 225);  // grid
  plinit();
  pladv(0);
  // Room on the left for the numbers and the label, on the right for the legend.
  plvpor(0.1, 0.6, 0.13, 0.9);
  plwind(r.x_lo, r.x_hi, r.y_lo, r.y_hi);
  draw_bands(bands, r, log_y);
  plschr(0, 0.85);
  plcol0(2);
  plbox("g", 0, 0, log_y ? "" : "g", 0, 0);
  if (log_y) log_y_axis(r);
  plcol0(1);
  plbox("bcnst", 0, 0, log_y ? "bc" : "bcnstv", 0, 0);
  pllab(text.x_label.c_str(), text.y_label.c_str(), text.title.c_str());
  draw_series(series, kFirstColor + static_cast<int>(bands.size()), log_y);
  draw_legend(series, bands);
  plend1();
  plsstrm(previous);
  return img;
}

}  // namespace medspring
