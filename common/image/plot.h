// A minimal line chart as PNG (axes, ticks, one line per series), for training
// curves and a run's metrics over time.
#pragma once

#include <string>
#include <vector>

#include "common/core/status.h"
#include "common/image/image.h"

namespace law::image {

struct Series {
  std::string name;
  std::vector<double> y;  // plotted at x[i], or at x = 0, 1, 2, ... when x is empty
  Rgb color = {40, 80, 230};
  std::vector<double> x = {};  // empty, or one value per y
  bool right_axis = false;     // scaled on a second y axis on the right (legend "name (right)")
};

// Non-finite values are not drawn. An error when no series has a finite value,
// when a series' x and y differ in length, or when the PNG cannot be written.
core::Status PlotLines(const std::string& path, const std::string& title, const std::string& x_label,
                       const std::vector<Series>& series, int width = 640, int height = 400);

}  // namespace law::image
