#include "common/image/plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "common/image/canvas.h"

namespace law::image {
namespace {

struct Range {
  double lo = INFINITY, hi = -INFINITY;
  void Add(double v) {
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

double XAt(const Series& s, size_t i) { return s.x.empty() ? static_cast<double>(i) : s.x[i]; }

}  // namespace

core::Status PlotLines(const std::string& path, const std::string& title, const std::string& x_label,
                       const std::vector<Series>& series, int width, int height) {
  Range xr, left_y, right_y;
  bool has_x = false, has_right = false;
  for (const auto& s : series) {
    if (!s.x.empty() && s.x.size() != s.y.size())
      return core::Status::InvalidArgument("plot '{}': series '{}' has {} x values for {} y values", title, s.name,
                                           s.x.size(), s.y.size());
    has_x |= !s.x.empty();
    has_right |= s.right_axis;
    bool any = false;
    for (size_t i = 0; i < s.y.size(); ++i)
      if (std::isfinite(s.y[i]) && std::isfinite(XAt(s, i))) {
        (s.right_axis ? right_y : left_y).Add(s.y[i]);
        if (!s.x.empty()) xr.Add(s.x[i]);
        any = true;
      }
    if (any && s.x.empty()) {  // an index series spans 0 .. size - 1
      xr.Add(0);
      xr.Add(static_cast<double>(s.y.size() - 1));
    }
  }
  if (left_y.empty() && right_y.empty()) return core::Status::InvalidArgument("plot '{}': no finite values", title);
  for (Range* r : {&left_y, &right_y}) {
    if (r->empty()) *r = {0, 1};
    if (r->hi - r->lo < 1e-9) *r = {r->lo - 0.5, r->hi + 0.5};
  }
  const bool centred = xr.hi - xr.lo < 1e-9;  // one x value: drawn in the middle
  const float left = 70, right = has_right ? 70 : 20, top = 40, bottom = 50;
  const float w = width - left - right, h = height - top - bottom;
  Canvas c(width, height, {255, 255, 255});
  auto px = [&](double x, double v, const Range& yr) {
    return Point2{left + static_cast<float>(centred ? 0.5 : (x - xr.lo) / (xr.hi - xr.lo)) * w,
                  top + static_cast<float>((yr.hi - v) / (yr.hi - yr.lo)) * h};
  };
  c.Line({left, top + h}, {left + w, top + h}, 1.5f, {0, 0, 0});
  c.Line({left, top}, {left, top + h}, 1.5f, {0, 0, 0});
  if (has_right) c.Line({left + w, top}, {left + w, top + h}, 1.5f, {0, 0, 0});
  for (int k = 0; k <= 4; ++k) {
    const float y = px(xr.lo, left_y.lo + (left_y.hi - left_y.lo) * k / 4, left_y).y;
    c.Line({left - 4, y}, {left, y}, 1, {0, 0, 0});
    c.Text({4, y - 7}, fmt::format("{:.3g}", left_y.lo + (left_y.hi - left_y.lo) * k / 4), 12, {0, 0, 0});
    if (has_right) {
      c.Line({left + w, y}, {left + w + 4, y}, 1, {0, 0, 0});
      c.Text({left + w + 8, y - 7}, fmt::format("{:.3g}", right_y.lo + (right_y.hi - right_y.lo) * k / 4), 12,
             {0, 0, 0});
    }
  }
  if (has_x) {
    for (int k = 0; k <= 4; ++k) {
      const double x = xr.lo + (xr.hi - xr.lo) * k / 4;
      const std::string label = fmt::format("{:.3g}", x);
      c.Text({px(x, left_y.lo, left_y).x - c.TextWidth(label, 12) / 2, top + h + 6}, label, 12, {0, 0, 0});
      if (centred) break;
    }
  } else {
    for (double i = 0; i <= xr.hi; ++i)
      c.Text({px(i, left_y.lo, left_y).x - 4, top + h + 6}, std::to_string(static_cast<int>(i)), 12, {0, 0, 0});
  }
  float legend_x = left + 10;
  for (const auto& s : series) {
    const Range& yr = s.right_axis ? right_y : left_y;
    std::vector<Point2> pts;
    for (size_t i = 0; i < s.y.size(); ++i)
      if (std::isfinite(s.y[i]) && std::isfinite(XAt(s, i))) pts.push_back(px(XAt(s, i), s.y[i], yr));
    c.Polyline(pts, 2.5f, s.color);
    if (pts.size() <= 200)  // markers only while they can be told apart
      for (const auto& p : pts) c.Disc(p, 3.5f, s.color);
    const std::string name = s.right_axis ? s.name + " (right)" : s.name;
    c.Line({legend_x, 28}, {legend_x + 18, 28}, 3, s.color);
    c.Text({legend_x + 22, 21}, name, 13, {0, 0, 0});
    legend_x += 40 + c.TextWidth(name, 13);
  }
  c.Text({left, 4}, title, 15, {0, 0, 0});
  c.Text({left + w / 2 - c.TextWidth(x_label, 13) / 2, static_cast<float>(height - 22)}, x_label, 13, {0, 0, 0});
  return WritePng(path, c.image());
}

}  // namespace law::image
