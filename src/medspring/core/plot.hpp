#pragma once
/// @file plot.hpp
/// @brief Line plots as RGB images, drawn by PLplot (its cairo memory driver): axes with their
/// numbers and labels in units, a title, a legend naming each series and band.

#include <array>
#include <string>
#include <vector>

#include "medspring/core/png.hpp"

namespace medspring {

/// @brief A line through points, with a marker at each.
struct PlotSeries {
  std::vector<std::array<double, 2>> points;  ///< (x, y)
  std::array<std::uint8_t, 3> color{40, 90, 200};
  std::string label;  ///< its name in the legend
};

/// @brief A horizontal band (y from lo to hi), e.g. a target range, drawn behind the series.
struct PlotBand {
  double lo = 0, hi = 0;
  std::array<std::uint8_t, 3> color{215, 240, 215};
  std::string label;  ///< its name in the legend
};

/// @brief A plot's words: its title and its axes' labels, each with its unit.
struct PlotText {
  std::string title, x_label, y_label;
};

/// @brief The series (lines with markers) and bands on axes that span them (log y if asked),
/// with `text` and a legend, `width` x `height` pixels on white. Empty series: an empty plot.
RgbImage plot_lines(const std::vector<PlotSeries>& series, const PlotText& text,
                    const std::vector<PlotBand>& bands = {}, int width = 640, int height = 400,
                    bool log_y = false);

}  // namespace medspring
