#include "common/metrics/metrics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace law::metrics {
namespace {

float Euclid(const Vec3& a, const Vec3& b) { return (a - b).norm(); }

TEST(Dtw, HandComputedDetour) {
  // P goes around a unit square's three sides, R is the direct unit step.
  std::vector<Vec3> p = {{0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0}};
  std::vector<Vec3> r = {{0, 0, 0}, {1, 0, 0}};
  // D[1][1] = sqrt2 + 0; D[2][1] = 1 + min(sqrt2, 1 + sqrt2, 1) = 2; D[3][1] = 0 + min(2, ., .) = 2.
  EXPECT_NEAR(Dtw(p, r), 2.0, 1e-6);
  EXPECT_NEAR(Ndtw(p, r), std::exp(-2.0 / (2 * 3.0)), 1e-6);
  EXPECT_NEAR(Dtw(r, r), 0.0, 1e-9);
}

TEST(Metrics, AgentThatNeverMoves) {
  EpisodeInput in;
  in.positions = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  in.stopped = false;
  in.goal = {4, 0, 0};
  in.start_goal_geodesic = 4;
  in.reference_dense = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  in.waypoints = {{0, 0, 0}, {2, 0, 0}, {4, 0, 0}};
  auto m = Evaluate(in, Euclid);
  EXPECT_FLOAT_EQ(m.tl, 0);
  EXPECT_FLOAT_EQ(m.ne, 4);
  EXPECT_FALSE(m.os);
  EXPECT_FALSE(m.success);
  EXPECT_FLOAT_EQ(m.spl, 0);
  // DTW = 0 + 1 + 2 (one distinct position against three reference points).
  EXPECT_NEAR(m.ndtw, std::exp(-3.0 / (3 * 3.0)), 1e-6);
  EXPECT_FLOAT_EQ(m.sdtw, 0);
  EXPECT_NEAR(m.wa, 1.0 / 3.0, 1e-6);
}

TEST(Metrics, PerfectAgent) {
  EpisodeInput in;
  in.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  in.stopped = true;
  in.goal = {2, 0, 0};
  in.start_goal_geodesic = 2;
  in.reference_dense = in.positions;
  in.waypoints = {{0, 0, 0}, {2, 0, 0}};
  auto m = Evaluate(in, Euclid);
  EXPECT_FLOAT_EQ(m.tl, 2);
  EXPECT_FLOAT_EQ(m.ne, 0);
  EXPECT_TRUE(m.os);
  EXPECT_TRUE(m.success);
  EXPECT_FLOAT_EQ(m.spl, 1);
  EXPECT_FLOAT_EQ(m.ndtw, 1);
  EXPECT_FLOAT_EQ(m.sdtw, 1);
  EXPECT_FLOAT_EQ(m.wa, 1);
}

TEST(Metrics, LongerPathScalesSplAndNdtw) {
  EpisodeInput in;
  in.positions = {{0, 0, 0}, {0, 0, 1}, {1, 0, 1}, {1, 0, 0}};
  in.stopped = true;
  in.goal = {1, 0, 0};
  in.start_goal_geodesic = 1;
  in.reference_dense = {{0, 0, 0}, {1, 0, 0}};
  in.waypoints = {{0, 0, 0}, {0.5f, 0, 0}, {1, 0, 0}};
  auto m = Evaluate(in, Euclid);
  EXPECT_FLOAT_EQ(m.tl, 3);
  EXPECT_NEAR(m.spl, 1.0 / 3.0, 1e-6);  // S * d / max(d, TL)
  EXPECT_NEAR(m.ndtw, std::exp(-1.0 / 3.0), 1e-6);
  EXPECT_NEAR(m.sdtw, m.ndtw, 1e-7);
  // (0.5, 0, 0) is 0.5 from (0,0,0) and (1,0,0): not strictly within 0.5.
  EXPECT_NEAR(m.wa, 2.0 / 3.0, 1e-6);
  MetricParams wide;
  wide.waypoint_threshold = 0.6f;
  EXPECT_FLOAT_EQ(Evaluate(in, Euclid, wide).wa, 1.0f);
}

TEST(Metrics, SinglePointReference) {
  std::vector<Vec3> p = {{0, 0, 0}, {3, 0, 4}};
  EXPECT_NEAR(Ndtw(p, {{0, 0, 0}}), std::exp(-5.0 / 3.0), 1e-6);
}

TEST(Metrics, RepeatedPositionsDoNotCountForNdtw) {
  std::vector<Vec3> r = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
  EXPECT_DOUBLE_EQ(Ndtw({{0, 0, 0}, {0, 0, 0}, {0, 0, 0}, {2, 0, 0}}, r), Ndtw({{0, 0, 0}, {2, 0, 0}}, r));
}

TEST(Metrics, UnreachableGoalAndSuccessBoundary) {
  EpisodeInput in;
  in.positions = {{0, 0, 0}, {1, 0, 0}};
  in.stopped = true;
  in.goal = {2, 0, 0};
  in.start_goal_geodesic = 2;
  in.reference_dense = {{0, 0, 0}, {2, 0, 0}};
  auto unreachable = [](const Vec3&, const Vec3&) { return INFINITY; };
  auto m = Evaluate(in, unreachable);
  EXPECT_TRUE(std::isinf(m.ne));
  EXPECT_FALSE(m.os);
  EXPECT_FALSE(m.success);
  EXPECT_FLOAT_EQ(m.spl, 0);
  // NE exactly 3.0 is not a success (strictly less than).
  in.goal = {4, 0, 0};
  auto edge = Evaluate(in, Euclid);
  EXPECT_FLOAT_EQ(edge.ne, 3.0f);
  EXPECT_FALSE(edge.success);
  EXPECT_FALSE(edge.os);  // 4 m and 3 m from the goal: never strictly within 3
}

TEST(Metrics, WhereTheEpisodeEndedAgainstTheRoute) {
  // An L-shaped reference: 4 m along +x, then 3 m along +z (7 m in all).
  const std::vector<Vec3> route = {{0, 0, 0}, {2, 0, 0}, {4, 0, 0}, {4, 0, 3}};
  // Beside the first leg, 1.5 m off it at x = 1: 1 m of 7 before the nearest point.
  auto a = NearestOnPath(route, {1, 0, -1.5f});
  EXPECT_FLOAT_EQ(a.distance, 1.5f);
  EXPECT_NEAR(a.progress, 1.0 / 7.0, 1e-6);
  // Inside the corner, nearer the second leg (0.5 m) than the first (1 m): 4 + 1 of 7.
  auto b = NearestOnPath(route, {3.5f, 0, 1});
  EXPECT_FLOAT_EQ(b.distance, 0.5f);
  EXPECT_NEAR(b.progress, 5.0 / 7.0, 1e-6);
  // Past the end, and before the start: the end points.
  auto c = NearestOnPath(route, {4, 0, 7});
  EXPECT_FLOAT_EQ(c.distance, 4);
  EXPECT_FLOAT_EQ(c.progress, 1);
  auto d = NearestOnPath(route, {-3, 0, -4});
  EXPECT_FLOAT_EQ(d.distance, 5);
  EXPECT_FLOAT_EQ(d.progress, 0);
  // One point (or none): its distance, all of it covered (or nothing measured).
  EXPECT_FLOAT_EQ(NearestOnPath({{1, 0, 1}}, {1, 0, 3}).distance, 2);
  EXPECT_FLOAT_EQ(NearestOnPath({{1, 0, 1}}, {1, 0, 3}).progress, 1);
  EXPECT_TRUE(std::isnan(NearestOnPath({}, {0, 0, 0}).distance));
  // Evaluate reports it for the final position against the dense reference.
  EpisodeInput in;
  in.positions = {{0, 0, 0}, {2, 0, 0}, {3.5f, 0, 1}};
  in.stopped = true;
  in.goal = {4, 0, 3};
  in.start_goal_geodesic = 7;
  in.reference_dense = route;
  auto m = Evaluate(in, Euclid);
  EXPECT_FLOAT_EQ(m.route_distance, 0.5f);
  EXPECT_NEAR(m.route_progress, 5.0 / 7.0, 1e-6);
  in.reference_dense.clear();
  EXPECT_TRUE(std::isnan(Evaluate(in, Euclid).route_progress));
}

TEST(Metrics, AggregateIsTheMean) {
  EpisodeMetrics a, b;
  a.tl = 2;
  a.ne = 1;
  a.success = true;
  a.spl = 1;
  a.ndtw = 0.8f;
  b.tl = 4;
  b.ne = 3;
  b.ndtw = 0.4f;
  auto s = Aggregate({a, b});
  EXPECT_DOUBLE_EQ(s.tl, 3);
  EXPECT_DOUBLE_EQ(s.ne, 2);
  EXPECT_DOUBLE_EQ(s.success, 0.5);
  EXPECT_NEAR(s.ndtw, 0.6, 1e-6);
  EXPECT_EQ(s.episodes, 2u);
  EXPECT_EQ(s.ToMap().at("success"), 0.5);
  EXPECT_EQ(s.ToMap().at("episodes"), 2);
  EpisodeMetrics never;  // no finite NE: left out of NE's mean only
  never.ne = std::numeric_limits<float>::infinity();
  never.tl = 6;
  auto t = Aggregate({a, b, never});
  EXPECT_DOUBLE_EQ(t.ne, 2);
  EXPECT_DOUBLE_EQ(t.tl, 4);
  EXPECT_TRUE(std::isinf(Aggregate({never}).ne));
  EXPECT_EQ(Aggregate({}).episodes, 0u);
}

}  // namespace
}  // namespace law::metrics
