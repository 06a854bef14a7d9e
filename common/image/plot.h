// Minimal charts as PNG: a line chart (axes, ticks, one line per series, optional
// error bars) for training curves and a run's metrics over time, and a grouped
// bar chart with intervals for metrics per category (e.g. per nDTW bin).
#pragma once

#include <cmath>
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
  // Empty, or one interval per y: a vertical error bar from lo[i] to hi[i] at x[i]
  // (non-finite ends are not drawn). The axis range includes the intervals.
  std::vector<double> lo = {}, hi = {};
  float thickness = 2.5f;
  bool markers = true;    // a disc at each point (while there are at most 200)
  bool in_legend = true;  // false: drawn but not listed (e.g. per-seed lines under their mean)
};

// Where an axis from lo to hi puts its labelled ticks: with `integers` (every x
// a whole number, as iterations are) the whole numbers from lo to hi, every
// ceil((hi - lo) / 10)-th one; otherwise round values: the multiples in [lo, hi]
// of a step of 1, 2, 2.5 or 5 times a power of ten, about five of them (0.2,
// 0.4, ... rather than 0.0312, 0.273, ...).
std::vector<double> AxisTicks(double lo, double hi, bool integers);
// A tick's label: as many decimals as the step between ticks needs.
std::string TickLabel(double v, const std::vector<double>& ticks);

// A vertical line across the plot at x (faint grey), its label at the top: e.g.
// where each DAgger iteration begins.
struct XMark {
  double x = 0;
  std::string label;
};

// Non-finite values are not drawn. An error when no series has a finite value,
// when a series' x, lo or hi and y differ in length, or when the PNG cannot be written.
core::Result<Image> DrawLines(const std::string& title, const std::string& x_label, const std::vector<Series>& series,
                              int width = 640, int height = 400, const std::vector<XMark>& marks = {});
core::Status PlotLines(const std::string& path, const std::string& title, const std::string& x_label,
                       const std::vector<Series>& series, int width = 640, int height = 400,
                       const std::vector<XMark>& marks = {});

struct BarSeries {
  std::string name;
  std::vector<double> values;  // one per category; a non-finite value draws no bar
  Rgb color = {40, 80, 230};
  std::vector<double> lo = {}, hi = {};  // empty, or an interval per category (an error bar)
};

// Categories along x, one bar per series in each, side by side.
struct BarChart {
  std::string title;
  std::string x_label;
  std::vector<std::string> categories;  // labels under the groups; '\n' starts a new line
  std::vector<BarSeries> series;
  double y_min = 0;    // bars rise from y_min
  double y_max = NAN;  // NaN: 10% above the largest value or interval end
  int width = 640;
  int height = 400;
};

// An error when there is no category or series, when a series' values, lo or hi
// are not one per category, when y_max <= y_min, or when the PNG cannot be written.
core::Result<Image> DrawBars(const BarChart& chart);
core::Status PlotBars(const std::string& path, const BarChart& chart);

}  // namespace law::image
