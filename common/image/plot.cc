#include "common/image/plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "common/image/canvas.h"

namespace law::image {

core::Status PlotLines(const std::string& path, const std::string& title, const std::string& x_label,
                       const std::vector<Series>& series, int width, int height) {
  double lo = INFINITY, hi = -INFINITY;
  size_t n = 0;
  for (const auto& s : series)
    for (double v : s.y)
      if (std::isfinite(v)) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        n = std::max(n, s.y.size());
      }
  if (n == 0) return core::Status::InvalidArgument("plot '{}': no finite values", title);
  if (hi - lo < 1e-9) {
    lo -= 0.5;
    hi += 0.5;
  }
  const float left = 70, right = 20, top = 40, bottom = 50;
  const float w = width - left - right, h = height - top - bottom;
  Canvas c(width, height, {255, 255, 255});
  auto px = [&](double i, double v) {
    return Point2{left + static_cast<float>(n > 1 ? i / (n - 1) : 0.5) * w,
                  top + static_cast<float>((hi - v) / (hi - lo)) * h};
  };
  c.Line({left, top + h}, {left + w, top + h}, 1.5f, {0, 0, 0});
  c.Line({left, top}, {left, top + h}, 1.5f, {0, 0, 0});
  for (int k = 0; k <= 4; ++k) {
    double v = lo + (hi - lo) * k / 4;
    Point2 p = px(0, v);
    c.Line({left - 4, p.y}, {left, p.y}, 1, {0, 0, 0});
    c.Text({4, p.y - 7}, fmt::format("{:.3g}", v), 12, {0, 0, 0});
  }
  for (size_t i = 0; i < n; ++i)
    c.Text({px(static_cast<double>(i), lo).x - 4, top + h + 6}, std::to_string(i), 12, {0, 0, 0});
  float legend_x = left + 10;
  for (const auto& s : series) {
    std::vector<Point2> pts;
    for (size_t i = 0; i < s.y.size(); ++i)
      if (std::isfinite(s.y[i])) pts.push_back(px(static_cast<double>(i), s.y[i]));
    c.Polyline(pts, 2.5f, s.color);
    for (const auto& p : pts) c.Disc(p, 3.5f, s.color);
    c.Line({legend_x, 28}, {legend_x + 18, 28}, 3, s.color);
    c.Text({legend_x + 22, 21}, s.name, 13, {0, 0, 0});
    legend_x += 40 + c.TextWidth(s.name, 13);
  }
  c.Text({left, 4}, title, 15, {0, 0, 0});
  c.Text({left + w / 2 - c.TextWidth(x_label, 13) / 2, static_cast<float>(height - 22)}, x_label, 13, {0, 0, 0});
  return WritePng(path, c.image());
}

}  // namespace law::image
