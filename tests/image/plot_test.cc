// Charts (common/image/plot.h), checked by what the pixels must show whatever
// the layout: bar areas proportional to the values, intervals that add pixels,
// and one clear error for inputs that do not fit together.
#include "common/image/plot.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

namespace law::image {
namespace {

constexpr Rgb kRed = {200, 30, 30};
constexpr Rgb kBlue = {30, 60, 200};

bool Is(const Image& img, int x, int y, Rgb c) {
  const uint8_t* p = img.At(x, y);
  return p[0] == c[0] && p[1] == c[1] && p[2] == c[2];
}

// Pixels of colour `c` below the title and legend row (y >= 40) in each run of
// columns that holds any, left to right.
std::vector<int> ColumnRuns(const Image& img, Rgb c) {
  std::vector<int> runs;
  bool in_run = false;
  for (int x = 0; x < img.width; ++x) {
    int count = 0;
    for (int y = 40; y < img.height; ++y) count += Is(img, x, y, c);
    if (count > 0 && !in_run) runs.push_back(0);
    if (count > 0) runs.back() += count;
    in_run = count > 0;
  }
  return runs;
}

int CountColour(const Image& img, Rgb c) {
  int n = 0;
  for (int y = 0; y < img.height; ++y)
    for (int x = 0; x < img.width; ++x) n += Is(img, x, y, c);
  return n;
}

BarChart TwoBars(double a, double b) {
  BarChart chart;
  chart.title = "SR per bin";
  chart.x_label = "bin";
  chart.categories = {"[0, 0.5)\nn=3", "[0.5, 1]\nn=4"};
  chart.series = {{"goal", {a, b}, kRed}};
  chart.y_max = 1;
  return chart;
}

TEST(PlotBars, BarAreasAreProportionalToValues) {
  auto img = DrawBars(TwoBars(0.25, 0.5));
  ASSERT_TRUE(img.ok()) << img.status().ToString();
  auto runs = ColumnRuns(*img, kRed);
  ASSERT_EQ(runs.size(), 2u);
  EXPECT_NEAR(static_cast<double>(runs[1]) / runs[0], 2.0, 0.1);
  EXPECT_GT(runs[0], 1000);
}

TEST(PlotBars, SeriesSitSideBySideInEachCategory) {
  BarChart chart = TwoBars(0.5, 0.5);
  chart.series.push_back({"law-pano", {0.5, 0.0}, kBlue});
  auto img = DrawBars(chart);
  ASSERT_TRUE(img.ok());
  auto red = ColumnRuns(*img, kRed), blue = ColumnRuns(*img, kBlue);
  ASSERT_EQ(red.size(), 2u);
  ASSERT_EQ(blue.size(), 1u);  // a value at y_min draws no bar
  EXPECT_NEAR(static_cast<double>(blue[0]) / red[0], 1.0, 0.05);
}

TEST(PlotBars, IntervalsAreDrawn) {
  BarChart plain = TwoBars(0.25, 0.5), with = plain;
  with.series[0].lo = {0.2, 0.4};
  with.series[0].hi = {0.3, 0.7};
  auto a = DrawBars(plain), b = DrawBars(with);
  ASSERT_TRUE(a.ok() && b.ok());
  // The error bars are dark: more dark pixels, fewer red ones (drawn over the bars).
  int dark_a = 0, dark_b = 0;
  for (int y = 0; y < a->height; ++y)
    for (int x = 0; x < a->width; ++x) {
      dark_a += Is(*a, x, y, {25, 25, 25});
      dark_b += Is(*b, x, y, {25, 25, 25});
    }
  EXPECT_GT(dark_b, dark_a + 20);
  EXPECT_LT(CountColour(*b, kRed), CountColour(*a, kRed));
}

TEST(PlotBars, InputsThatDoNotFitAreErrors) {
  BarChart chart = TwoBars(0.1, 0.2);
  chart.series[0].values = {0.1};
  auto r = DrawBars(chart);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("series 'goal' has 1 values for 2 categories"), std::string::npos)
      << r.status().message();
  chart = TwoBars(0.1, 0.2);
  chart.series[0].hi = {0.3};
  EXPECT_FALSE(DrawBars(chart).ok());
  chart = TwoBars(0.1, 0.2);
  chart.categories.clear();
  chart.series[0].values.clear();
  EXPECT_FALSE(DrawBars(chart).ok());
  chart = TwoBars(0.1, 0.2);
  chart.y_max = -1;
  EXPECT_FALSE(DrawBars(chart).ok());
}

TEST(PlotBars, WritesAPng) {
  const std::string path = (std::filesystem::path(testing::TempDir()) / "bars.png").string();
  ASSERT_TRUE(PlotBars(path, TwoBars(0.3, 0.6)).ok());
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {};
  in.read(sig, 8);
  EXPECT_EQ(std::string(sig, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  std::filesystem::remove(path);
}

TEST(PlotLines, ErrorBarsAndThinUnlistedLines) {
  Series mean{"SR", {0.2, 0.4, 0.5}, kRed, {1, 2, 3}};
  auto plain = DrawLines("val_unseen SR", "iteration", {mean});
  mean.lo = {0.1, 0.3, 0.45};
  mean.hi = {0.3, 0.5, 0.55};
  auto with = DrawLines("val_unseen SR", "iteration", {mean});
  ASSERT_TRUE(plain.ok() && with.ok());
  EXPECT_GT(CountColour(*with, {25, 25, 25}), CountColour(*plain, {25, 25, 25}) + 20);

  // A per-seed line left out of the legend adds its (thin) line and nothing in the legend row.
  Series seed{"seed 1", {0.1, 0.5, 0.6}, kBlue, {1, 2, 3}};
  seed.thickness = 1;
  seed.markers = false;
  seed.in_legend = false;
  auto both = DrawLines("val_unseen SR", "iteration", {mean, seed});
  ASSERT_TRUE(both.ok());
  EXPECT_GT(CountColour(*both, kBlue), 0);
  for (int y = 0; y < 36; ++y)  // the legend row and the title
    for (int x = 0; x < both->width; ++x) ASSERT_FALSE(Is(*both, x, y, kBlue)) << x << "," << y;
  seed.in_legend = true;
  auto listed = DrawLines("val_unseen SR", "iteration", {mean, seed});
  ASSERT_TRUE(listed.ok());
  int legend_blue = 0;
  for (int y = 0; y < 36; ++y)
    for (int x = 0; x < listed->width; ++x) legend_blue += Is(*listed, x, y, kBlue);
  EXPECT_GT(legend_blue, 0);
}

TEST(PlotLines, WholeNumberAxesAreLabelledAtWholeNumbers) {
  // Checkpoint iterations 1..6: every one labelled, not 1, 2.25, 3.5, ...
  EXPECT_EQ(AxisTicks(1, 6, true), (std::vector<double>{1, 2, 3, 4, 5, 6}));
  // 0..40 in steps of ceil(40 / 10) = 4: eleven labels; a range not starting at a whole number starts at the next.
  const auto forty = AxisTicks(0, 40, true);
  ASSERT_EQ(forty.size(), 11u);
  EXPECT_EQ(forty[1], 4);
  EXPECT_EQ(forty.back(), 40);
  EXPECT_EQ(AxisTicks(0.5, 3, true), (std::vector<double>{1, 2, 3}));
  // Anything else: round values inside the range, about five of them (a step of 1,
  // 2, 2.5 or 5 x 10^k): 0..1 in 0.2, a run's 0.164..406 s in 100, beta's
  // 0.0312..1 in 0.2, a loss's 0.55..1.45 in 0.2.
  const auto unit = AxisTicks(0, 1, false);
  ASSERT_EQ(unit.size(), 6u);
  for (size_t i = 0; i < unit.size(); ++i) EXPECT_NEAR(unit[i], 0.2 * static_cast<double>(i), 1e-12);
  EXPECT_EQ(AxisTicks(0.164, 406, false), (std::vector<double>{100, 200, 300, 400}));
  const auto beta = AxisTicks(0.0312, 1, false);
  ASSERT_EQ(beta.size(), 5u);
  EXPECT_NEAR(beta.front(), 0.2, 1e-12);
  EXPECT_NEAR(beta.back(), 1.0, 1e-12);
  const auto loss = AxisTicks(0.55, 1.45, false);
  ASSERT_EQ(loss.size(), 5u);
  EXPECT_NEAR(loss.front(), 0.6, 1e-12);
  EXPECT_NEAR(loss.back(), 1.4, 1e-12);
  // A narrow range still gets two: 0.5..0.52 in 0.005 steps.
  EXPECT_GE(AxisTicks(0.5, 0.52, false).size(), 2u);
  // Labels with the decimals the step needs.
  EXPECT_EQ(TickLabel(0.4, loss), "0.4");
  EXPECT_EQ(TickLabel(200, AxisTicks(0.164, 406, false)), "200");
  EXPECT_EQ(TickLabel(0.25, {0, 0.25, 0.5}), "0.25");
}

TEST(PlotLines, IntervalsOfAnotherLengthAreErrors) {
  Series s{"SR", {0.2, 0.4}, kRed};
  s.hi = {0.3};
  auto r = DrawLines("t", "x", {s});
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.status().message().find("series 'SR' has 1 hi values for 2 y values"), std::string::npos)
      << r.status().message();
}

}  // namespace
}  // namespace law::image
