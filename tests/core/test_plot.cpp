// Plots a person can read: the title and the axes' labels are drawn (dark text where they
// go), and the legend shows each series' and band's colour beside the plot.
#include "medspring/core/plot.hpp"

#include <gtest/gtest.h>

#include <cmath>

using namespace medspring;

namespace {

// Pixels within `tolerance` of `rgb` in columns [x0, x1) and rows [y0, y1).
int count(const RgbImage& im, std::array<int, 3> rgb, int x0, int x1, int y0, int y1,
          int tolerance = 40) {
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const auto* p = im.at(x, y);
      if (std::abs(p[0] - rgb[0]) + std::abs(p[1] - rgb[1]) + std::abs(p[2] - rgb[2]) <= tolerance)
        ++n;
    }
  return n;
}

std::vector<PlotSeries> two_series() {
  PlotSeries a, b;
  a.color = {220, 20, 20};
  a.label = "hybrid";
  b.color = {20, 20, 220};
  b.label = "surface-only";
  for (int k = 0; k <= 10; ++k) {
    a.points.push_back({0.1 * k, 0.5 * k});
    b.points.push_back({0.1 * k, 0.3 * k + 1});
  }
  return {a, b};
}

// Text's pixels (antialiased): dark in every channel.
int dark(const RgbImage& im, int x0, int x1, int y0, int y1) {
  int n = 0;
  for (int y = y0; y < y1; ++y)
    for (int x = x0; x < x1; ++x) {
      const auto* p = im.at(x, y);
      if (p[0] < 140 && p[1] < 140 && p[2] < 140) ++n;
    }
  return n;
}

// Separate runs of rows with dark pixels in columns [x0, x1): the lines of text there.
int text_rows(const RgbImage& im, int x0, int x1) {
  int runs = 0;
  bool in = false;
  for (int y = 0; y < im.height; ++y) {
    const bool d = dark(im, x0, x1, y, y + 1) > 0;
    if (d && !in) ++runs;
    in = d;
  }
  return runs;
}

}  // namespace

TEST(Plot, TitleAndAxisLabelsAreDrawn) {
  const int w = 640, h = 400;
  const RgbImage bare = plot_lines(two_series(), {}, {}, w, h);
  const RgbImage labelled =
      plot_lines(two_series(), {"The title", "displacement (mm)", "force (N)"}, {}, w, h);
  // The y label left of the numbers, the x label below them, the title above the plot.
  EXPECT_GT(dark(labelled, 0, 35, 0, h), dark(bare, 0, 35, 0, h) + 50);
  EXPECT_GT(dark(labelled, 0, w, h - 28, h), dark(bare, 0, w, h - 28, h) + 50);
  EXPECT_GT(dark(labelled, 0, w, 0, 35), dark(bare, 0, w, 0, 35) + 50);
}

TEST(Plot, TheLegendShowsEachSeriesAndBandBesideThePlot) {
  const int w = 640, h = 400;
  const std::vector<PlotBand> band = {{1.0, 2.0, {150, 230, 150}, "the target"}};
  const RgbImage im = plot_lines(two_series(), {"t", "x (mm)", "y (N)"}, band, w, h);
  const int legend_x = static_cast<int>(0.62 * w);
  EXPECT_GT(count(im, {220, 20, 20}, legend_x, w, 0, h), 10);        // the hybrid's line
  EXPECT_GT(count(im, {20, 20, 220}, legend_x, w, 0, h), 10);        // the surface-only model's
  EXPECT_GT(dark(im, legend_x, w, 0, h), 200);                       // and their names
  EXPECT_GT(count(im, {150, 230, 150}, legend_x, w, 0, h, 20), 50);  // the band's box
  // And the data themselves, left of the legend.
  EXPECT_GT(count(im, {220, 20, 20}, 0, legend_x, 0, h), 100);
  EXPECT_GT(count(im, {150, 230, 150}, 0, legend_x, 0, h, 20), 1000);
  EXPECT_EQ(plot_lines({}, {}, {}, w, h).width, w);  // nothing to plot: an empty plot
}

TEST(Plot, ALogAxisIsNumberedAtOneTwoAndFive) {
  PlotSeries s;
  s.label = "s";
  for (int k = 0; k < 6; ++k) s.points.push_back({static_cast<double>(k), 0.2 * std::pow(2.0, k)});
  const RgbImage lin = plot_lines({s}, {"", "", ""}, {}, 640, 400, false);
  const RgbImage log = plot_lines({s}, {"", "", ""}, {}, 640, 400, true);
  // The numbers left of the axis: 0.2, 0.5, 1, 2 and 5, not the decades alone.
  EXPECT_GE(text_rows(log, 35, 62), 5);
  EXPECT_NE(lin.pixels, log.pixels);
}
