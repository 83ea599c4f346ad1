#pragma once
/// @file plot.hpp
/// @brief Line plots as RGB images (no text: the numbers go to the CSV beside each plot).

#include <array>
#include <vector>

#include "medspring/core/png.hpp"

namespace medspring {

struct PlotSeries {
  std::vector<std::array<double, 2>> points;  ///< (x, y)
  std::array<std::uint8_t, 3> color{40, 90, 200};
};

/// @brief A horizontal band (y from lo to hi), e.g. a target range, drawn behind the series.
struct PlotBand {
  double lo = 0, hi = 0;
  std::array<std::uint8_t, 3> color{215, 240, 215};
};

/// @brief Renders the series (lines with dot markers) over grid lines at "nice" steps, on a
/// white background; axes span the data (and the bands) with a margin.
RgbImage plot_lines(const std::vector<PlotSeries>& series, const std::vector<PlotBand>& bands = {},
                    int width = 640, int height = 400, bool log_y = false);

}  // namespace medspring
