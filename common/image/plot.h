// A minimal line chart as PNG (axes, ticks, one line per series), for training curves.
#pragma once

#include <string>
#include <vector>

#include "common/core/status.h"
#include "common/image/image.h"

namespace law::image {

struct Series {
  std::string name;
  std::vector<double> y;  // plotted at x = 0, 1, 2, ...
  Rgb color = {40, 80, 230};
};

core::Status PlotLines(const std::string& path, const std::string& title, const std::string& x_label,
                       const std::vector<Series>& series, int width = 640, int height = 400);

}  // namespace law::image
