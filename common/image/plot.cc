#include "common/image/plot.h"

#include <fmt/format.h>

#include <algorithm>
#include <cmath>

#include "common/image/canvas.h"

namespace law::image {
namespace {

constexpr Rgb kBlack = {0, 0, 0};
constexpr Rgb kIntervalColour = {25, 25, 25};
constexpr float kLegendRow = 18;

struct Range {
  double lo = INFINITY, hi = -INFINITY;
  void Add(double v) {
    if (!std::isfinite(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

double XAt(const Series& s, size_t i) { return s.x.empty() ? static_cast<double>(i) : s.x[i]; }

// One legend entry: a short line in the colour, then the name.
struct LegendEntry {
  std::string name;
  Rgb color;
};

// Rows of entries that fit between x = `left` and `right`; returns the rows used.
int DrawLegend(Canvas& c, const std::vector<LegendEntry>& entries, float left, float right, bool draw) {
  float x = left, y = 21;
  int rows = entries.empty() ? 0 : 1;
  for (const auto& e : entries) {
    const float w = 40 + c.TextWidth(e.name, 13);
    if (x + w > right && x > left) {
      x = left;
      y += kLegendRow;
      ++rows;
    }
    if (draw) {
      c.Line({x, y + 7}, {x + 18, y + 7}, 3, e.color);
      c.Text({x + 22, y}, e.name, 13, kBlack);
    }
    x += w;
  }
  return rows;
}

// A y axis (left, or right at x = `at`): the line, round ticks and their labels.
void DrawYAxis(Canvas& c, const Range& yr, float at, float top, float h, bool right = false) {
  c.Line({at, top}, {at, top + h}, 1.5f, kBlack);
  const std::vector<double> ticks = AxisTicks(yr.lo, yr.hi, false);
  for (double v : ticks) {
    const float y = top + static_cast<float>((yr.hi - v) / (yr.hi - yr.lo)) * h;
    c.Line({right ? at : at - 4, y}, {right ? at + 4 : at, y}, 1, kBlack);
    c.Text({right ? at + 8 : 4, y - 7}, TickLabel(v, ticks), 12, kBlack);
  }
}

void DrawErrorBar(Canvas& c, float x, float y_lo, float y_hi, float cap) {
  c.Line({x, y_lo}, {x, y_hi}, 1.5f, kIntervalColour);
  c.Line({x - cap, y_lo}, {x + cap, y_lo}, 1.5f, kIntervalColour);
  c.Line({x - cap, y_hi}, {x + cap, y_hi}, 1.5f, kIntervalColour);
}

std::vector<std::string> SplitLines(const std::string& s) {
  std::vector<std::string> out(1);
  for (char ch : s) {
    if (ch == '\n')
      out.emplace_back();
    else
      out.back() += ch;
  }
  return out;
}

}  // namespace

namespace {

// The round step for about `target` intervals over `span`: 1, 2, 2.5 or 5 x 10^k.
double RoundStep(double span, double target) {
  const double raw = span / target, mag = std::pow(10.0, std::floor(std::log10(raw))), r = raw / mag;
  return (r <= 1 ? 1 : r <= 2 ? 2 : r <= 2.5 ? 2.5 : r <= 5 ? 5 : 10) * mag;
}

}  // namespace

std::vector<double> AxisTicks(double lo, double hi, bool integers) {
  std::vector<double> ticks;
  if (integers) {
    const double step = std::max(1.0, std::ceil((hi - lo) / 10));
    for (double x = std::ceil(lo); x <= hi + 1e-9; x += step) ticks.push_back(x);
    return ticks;
  }
  if (!(hi > lo) || !std::isfinite(lo) || !std::isfinite(hi)) return {lo};
  for (double target : {5.0, 10.0}) {  // at least two ticks in the range
    const double step = RoundStep(hi - lo, target);
    ticks.clear();
    for (double k = std::ceil(lo / step - 1e-9); k * step <= hi + 1e-9 * step; k += 1)
      ticks.push_back(std::abs(k) < 1e-12 ? 0.0 : k * step);
    if (ticks.size() >= 2) break;
  }
  return ticks;
}

std::string TickLabel(double v, const std::vector<double>& ticks) {
  const double step = ticks.size() >= 2 ? ticks[1] - ticks[0] : std::abs(v);
  int decimals = 0;
  if (step > 0 && step < 1) {
    decimals = static_cast<int>(std::ceil(-std::log10(step) - 1e-9));
    if (std::abs(std::round(step * std::pow(10.0, decimals)) - step * std::pow(10.0, decimals)) > 1e-6) ++decimals;
  }
  return fmt::format("{:.{}f}", v, decimals);
}

core::Result<Image> DrawLines(const std::string& title, const std::string& x_label, const std::vector<Series>& series,
                              int width, int height, const std::vector<XMark>& marks) {
  Range xr, left_y, right_y;
  bool has_right = false, whole_x = true;
  for (const auto& s : series) {
    for (const auto& [v, what] : {std::pair{&s.x, "x"}, std::pair{&s.lo, "lo"}, std::pair{&s.hi, "hi"}})
      if (!v->empty() && v->size() != s.y.size())
        return core::Status::InvalidArgument("plot '{}': series '{}' has {} {} values for {} y values", title, s.name,
                                             v->size(), what, s.y.size());
    has_right |= s.right_axis;
    bool any = false;
    Range& yr = s.right_axis ? right_y : left_y;
    for (size_t i = 0; i < s.y.size(); ++i)
      if (std::isfinite(s.y[i]) && std::isfinite(XAt(s, i))) {
        yr.Add(s.y[i]);
        if (!s.lo.empty()) yr.Add(s.lo[i]);
        if (!s.hi.empty()) yr.Add(s.hi[i]);
        if (!s.x.empty()) xr.Add(s.x[i]);
        whole_x &= s.x.empty() || s.x[i] == std::floor(s.x[i]);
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
  Canvas c(width, height, {255, 255, 255});
  std::vector<LegendEntry> legend;
  for (const auto& s : series)
    if (s.in_legend) legend.push_back({s.right_axis ? s.name + " (right)" : s.name, s.color});
  const float left = 70, right = has_right ? 70 : 20, bottom = 50;
  const int rows = DrawLegend(c, legend, left + 10, static_cast<float>(width) - right, false);
  const float top = 40 + kLegendRow * std::max(0, rows - 1);
  const float w = width - left - right, h = height - top - bottom;
  auto px = [&](double x, double v, const Range& yr) {
    return Point2{left + static_cast<float>(centred ? 0.5 : (x - xr.lo) / (xr.hi - xr.lo)) * w,
                  top + static_cast<float>((yr.hi - v) / (yr.hi - yr.lo)) * h};
  };
  for (const XMark& m : marks) {  // behind the lines
    if (!std::isfinite(m.x) || m.x < xr.lo || m.x > xr.hi) continue;
    const float x = px(m.x, left_y.lo, left_y).x;
    c.Line({x, top}, {x, top + h}, 1, {190, 190, 190});
    c.Text({x + 3, top + 2}, m.label, 11, {120, 120, 120});
  }
  c.Line({left, top + h}, {left + w, top + h}, 1.5f, kBlack);
  DrawYAxis(c, left_y, left, top, h);
  if (has_right) DrawYAxis(c, right_y, left + w, top, h, /*right=*/true);
  const std::vector<double> xticks = centred ? std::vector<double>{xr.lo} : AxisTicks(xr.lo, xr.hi, whole_x);
  for (double x : xticks) {
    const std::string label = whole_x ? fmt::format("{:.0f}", x) : TickLabel(x, xticks);
    const float at = px(x, left_y.lo, left_y).x;
    c.Line({at, top + h}, {at, top + h + 4}, 1, kBlack);
    c.Text({at - c.TextWidth(label, 12) / 2, top + h + 6}, label, 12, kBlack);
  }
  for (const auto& s : series) {
    const Range& yr = s.right_axis ? right_y : left_y;
    std::vector<Point2> pts;
    for (size_t i = 0; i < s.y.size(); ++i) {
      if (!std::isfinite(s.y[i]) || !std::isfinite(XAt(s, i))) continue;
      pts.push_back(px(XAt(s, i), s.y[i], yr));
      if (!s.lo.empty() && !s.hi.empty() && std::isfinite(s.lo[i]) && std::isfinite(s.hi[i]))
        DrawErrorBar(c, pts.back().x, px(0, s.lo[i], yr).y, px(0, s.hi[i], yr).y, 4);
    }
    c.Polyline(pts, s.thickness, s.color);
    if (s.markers && pts.size() <= 200)  // markers only while they can be told apart
      for (const auto& p : pts) c.Disc(p, 3.5f, s.color);
  }
  DrawLegend(c, legend, left + 10, static_cast<float>(width) - right, true);
  c.Text({left, 4}, title, 15, kBlack);
  c.Text({left + w / 2 - c.TextWidth(x_label, 13) / 2, static_cast<float>(height - 22)}, x_label, 13, kBlack);
  return std::move(c.image());
}

core::Status PlotLines(const std::string& path, const std::string& title, const std::string& x_label,
                       const std::vector<Series>& series, int width, int height, const std::vector<XMark>& marks) {
  LAW_ASSIGN_OR_RETURN(Image img, DrawLines(title, x_label, series, width, height, marks));
  return WritePng(path, img);
}

core::Result<Image> DrawBars(const BarChart& chart) {
  const size_t n = chart.categories.size();
  if (n == 0 || chart.series.empty())
    return core::Status::InvalidArgument("bar chart '{}': {} categories and {} series (needs at least one of each)",
                                         chart.title, n, chart.series.size());
  Range yr;
  yr.Add(chart.y_min);
  for (const auto& s : chart.series) {
    for (const auto& [v, what] : {std::pair{&s.values, "values"}, std::pair{&s.lo, "lo"}, std::pair{&s.hi, "hi"}})
      if (v->size() != n && (v == &s.values || !v->empty()))  // values always, intervals when given
        return core::Status::InvalidArgument("bar chart '{}': series '{}' has {} {} for {} categories", chart.title,
                                             s.name, v->size(), what, n);
    for (size_t i = 0; i < n; ++i) {
      yr.Add(s.values[i]);
      if (!s.hi.empty()) yr.Add(s.hi[i]);
    }
  }
  yr.lo = chart.y_min;
  if (std::isnan(chart.y_max)) {
    yr.hi = yr.hi > yr.lo ? yr.lo + (yr.hi - yr.lo) * 1.1 : yr.lo + 1;
  } else {
    yr.hi = chart.y_max;
    if (!(yr.hi > yr.lo))
      return core::Status::InvalidArgument("bar chart '{}': y_max {} is not above y_min {}", chart.title, chart.y_max,
                                           chart.y_min);
  }
  Canvas c(chart.width, chart.height, {255, 255, 255});
  std::vector<LegendEntry> legend;
  for (const auto& s : chart.series) legend.push_back({s.name, s.color});
  size_t label_lines = 1;
  for (const auto& cat : chart.categories) label_lines = std::max(label_lines, SplitLines(cat).size());
  const float left = 70, right = 20, bottom = 34 + 15.0f * label_lines;
  const int rows = DrawLegend(c, legend, left + 10, static_cast<float>(chart.width) - right, false);
  const float top = 40 + kLegendRow * std::max(0, rows - 1);
  const float w = chart.width - left - right, h = chart.height - top - bottom;
  auto py = [&](double v) {
    return top + static_cast<float>((yr.hi - std::clamp(v, yr.lo, yr.hi)) / (yr.hi - yr.lo)) * h;
  };
  DrawYAxis(c, yr, left, top, h);
  const float group = w / static_cast<float>(n), bar = group * 0.8f / static_cast<float>(chart.series.size());
  for (size_t i = 0; i < n; ++i) {
    const float x0 = left + group * static_cast<float>(i) + group * 0.1f;
    for (size_t k = 0; k < chart.series.size(); ++k) {
      const BarSeries& s = chart.series[k];
      const float bx = x0 + bar * static_cast<float>(k);
      if (std::isfinite(s.values[i]) && s.values[i] > yr.lo)
        c.FillPolygon({{bx + 1, py(s.values[i])},
                       {bx + bar - 1, py(s.values[i])},
                       {bx + bar - 1, py(yr.lo)},
                       {bx + 1, py(yr.lo)}},
                      s.color);
      if (!s.lo.empty() && !s.hi.empty() && std::isfinite(s.lo[i]) && std::isfinite(s.hi[i]))
        DrawErrorBar(c, bx + bar / 2, py(s.lo[i]), py(s.hi[i]), std::min(6.0f, bar / 4));
    }
    float y = top + h + 6;
    for (const auto& line : SplitLines(chart.categories[i])) {
      c.Text({x0 + group * 0.4f - c.TextWidth(line, 12) / 2, y}, line, 12, kBlack);
      y += 15;
    }
  }
  c.Line({left, top + h}, {left + w, top + h}, 1.5f, kBlack);
  DrawLegend(c, legend, left + 10, static_cast<float>(chart.width) - right, true);
  c.Text({left, 4}, chart.title, 15, kBlack);
  c.Text({left + w / 2 - c.TextWidth(chart.x_label, 13) / 2, static_cast<float>(chart.height - 22)}, chart.x_label, 13,
         kBlack);
  return std::move(c.image());
}

core::Status PlotBars(const std::string& path, const BarChart& chart) {
  LAW_ASSIGN_OR_RETURN(Image img, DrawBars(chart));
  return WritePng(path, img);
}

}  // namespace law::image
