#include "common/oracle/oracle.h"

#include <gtest/gtest.h>

#include <cmath>

#include "tests/testing/fixtures.h"

namespace law::oracle {
namespace {

using geometry::DegToRad;
using geometry::QuatFromHeading;

class OpenRoom : public ::testing::Test {
 protected:
  void SetUp() override {
    mesh_ = testing::BoxRoom(-6, -4, 6, 4);
    auto nav = nav::NavMesh::Build(mesh_);
    ASSERT_TRUE(nav.ok()) << nav.status().ToString();
    nav_ = std::move(nav).value();
  }
  Vec3 P(float x, float z) { return *nav_->Snap(Vec3(x, 0, z)); }
  Pose At(float x, float z, float heading_deg = 0) { return {P(x, z), QuatFromHeading(DegToRad(heading_deg))}; }
  scene::Mesh mesh_;
  std::unique_ptr<nav::NavMesh> nav_;
};

TEST_F(OpenRoom, FollowerGoesForwardTurnsTowardsAndStops) {
  nav::ShortestPathFollower f(*nav_);
  EXPECT_EQ(*f.NextAction(At(0, 0), P(0, -3)), agent::Action::kMoveForward);  // straight ahead (-z)
  EXPECT_EQ(*f.NextAction(At(0, 0), P(3, 0)), agent::Action::kTurnRight);     // +x is to the right
  EXPECT_EQ(*f.NextAction(At(0, 0), P(-3, 0)), agent::Action::kTurnLeft);
  EXPECT_EQ(*f.NextAction(At(0, 0), P(0.3f, 0.2f)), agent::Action::kStop);  // within 0.5 m
  // Within one turn angle (15 deg) counts as ahead; beyond it, turn.
  const float d = 3;
  EXPECT_EQ(*f.NextAction(At(0, 0), P(-d * std::sin(DegToRad(14)), -d * std::cos(DegToRad(14)))),
            agent::Action::kMoveForward);
  EXPECT_EQ(*f.NextAction(At(0, 0), P(-d * std::sin(DegToRad(17)), -d * std::cos(DegToRad(17)))),
            agent::Action::kTurnLeft);
  // Directly behind: either turn reduces the angle; both are acceptable, but it must turn.
  auto behind = *f.NextAction(At(0, 0), P(0, 3));
  EXPECT_TRUE(behind == agent::Action::kTurnLeft || behind == agent::Action::kTurnRight);
}

TEST_F(OpenRoom, GoalOracleStopsWithinHalfAMetre) {
  GoalOracle g(*nav_, P(4, 0));
  EXPECT_EQ(*g.Label(At(3.6f, 0, 90)), agent::Action::kStop);
  EXPECT_EQ(*g.Label(At(3.4f, 0, -90)), agent::Action::kMoveForward);  // heading -90 looks along +x
}

TEST_F(OpenRoom, TheStopRadiusMovesWhereTheOraclesStop) {
  // 1.2 m short of the goal (and of the LAW oracle's last waypoint), facing it:
  // forward at VLN-CE's 0.5 m, STOP at a stop radius of 1.5 m; 1.7 m short: forward at both.
  const Vec3 goal = P(4, 0);
  std::vector<Vec3> w = {P(-4, 0), P(0, 0), goal};
  GoalOracle g(*nav_, goal), g15(*nav_, goal, 1.5f);
  LawOracle law(*nav_, w, goal), law15(*nav_, w, goal, 1.5f);
  EXPECT_EQ(*g.Label(At(2.8f, 0, -90)), agent::Action::kMoveForward);
  EXPECT_EQ(*law.Label(At(2.8f, 0, -90)), agent::Action::kMoveForward);
  EXPECT_EQ(*g15.Label(At(2.8f, 0, -90)), agent::Action::kStop);
  EXPECT_EQ(*law15.Label(At(2.8f, 0, -90)), agent::Action::kStop);
  EXPECT_EQ(*law15.TargetIndex(At(2.8f, 0)), -1);
  EXPECT_EQ(*g15.Label(At(2.3f, 0, -90)), agent::Action::kMoveForward);
  EXPECT_EQ(*law15.Label(At(2.3f, 0, -90)), agent::Action::kMoveForward);
  // The candidates keep their 0.5 m: 0.8 m before w1, w1 is still the target.
  EXPECT_EQ(*law15.TargetIndex(At(-0.8f, 0)), 1);
  // MakeOracle passes the spec's radius on.
  episodes::Episode ep;
  ep.episode_id = "r";
  ep.start_position = P(-4, 0);
  ep.goals.push_back({goal, 3.0f});
  ep.reference_path = w;
  for (OracleKind kind : {OracleKind::kGoal, OracleKind::kLawPano}) {
    OracleSpec spec{kind};
    spec.stop_radius = 1.5f;
    auto o = MakeOracle(spec, *nav_, ep, nullptr);
    ASSERT_TRUE(o.ok()) << o.status().ToString();
    EXPECT_EQ(*(*o)->Label(At(2.8f, 0, -90)), agent::Action::kStop) << spec.Name();
    spec.stop_radius = agent::kGoalRadius;
    EXPECT_EQ(*(*MakeOracle(spec, *nav_, ep, nullptr))->Label(At(2.8f, 0, -90)), agent::Action::kMoveForward);
  }
}

TEST_F(OpenRoom, LawTargetsTheNearestCandidateNearerTheGoal) {
  std::vector<Vec3> w = {P(-4, 0), P(-2, 0), P(0, 0), P(2, 0), P(4, 0)};
  LawOracle law(*nav_, w, w.back());
  // 0.2 m from w1: w1 is not a candidate (within 0.5 m), w2 is the nearest one.
  EXPECT_EQ(*law.TargetIndex(At(-2.2f, 0)), 2);
  // 0.6 m behind w1 (farther from the goal than w1): w1 is the target again.
  EXPECT_EQ(*law.TargetIndex(At(-2.6f, 0)), 1);
  // Off the path: w1 is the nearest waypoint (2.62 m) but farther from the goal than
  // the agent; the target is w2 (2.77 m), the nearest one nearer the goal.
  EXPECT_EQ(*law.TargetIndex(At(-1.2f, 2.5f)), 2);
  // Within 0.5 m of the last waypoint: STOP.
  EXPECT_EQ(*law.TargetIndex(At(3.6f, 0)), -1);
  EXPECT_EQ(*law.Label(At(3.6f, 0)), agent::Action::kStop);
  // Heading -90 looks along +x, towards w2 from (-2.2, 0).
  EXPECT_EQ(*law.Label(At(-2.2f, 0, -90)), agent::Action::kMoveForward);
}

TEST_F(OpenRoom, TheLookaheadSetsHowFarTheCandidatesMustBe) {
  // Step-like waypoints 0.25 m apart along +x. From (-0.1, 0) the nearest candidate
  // beyond 0.5 m is the one at x = 0.5 (index 2, 0.6 m away); beyond 1.0 m, the one
  // at x = 1.0 (index 4, 1.1 m).
  std::vector<Vec3> w;
  for (int i = 0; i <= 16; ++i) w.push_back(P(0.25f * i, 0));
  LawOracle rule(*nav_, w, w.back()), far(*nav_, w, w.back(), agent::kGoalRadius, 1.0f);
  EXPECT_EQ(*rule.TargetIndex(At(-0.1f, 0)), 2);
  EXPECT_EQ(*far.TargetIndex(At(-0.1f, 0)), 4);
  // 0.2 m beside the path, facing along it (+x: heading -90, so -z is on the left):
  // the 0.5 m rule aims at (0.5, 0), atan(0.2 / 0.6) = 18.4 deg off, beyond one turn;
  // the 1.0 m look-ahead at (1.0, 0), atan(0.2 / 1.1) = 10.3 deg off: forward.
  EXPECT_EQ(*rule.Label(At(-0.1f, 0.2f, -90)), agent::Action::kTurnLeft);
  EXPECT_EQ(*far.Label(At(-0.1f, 0.2f, -90)), agent::Action::kMoveForward);
  // The spec carries it to MakeOracle's LAW oracles.
  episodes::Episode ep;
  ep.episode_id = "1";
  ep.start_position = w.front();
  ep.goals = {{w.back(), 0.5f}};
  ep.reference_path = w;
  OracleSpec spec = *ParseOracle("law-pano");
  spec.lookahead = 1.0f;
  auto o = MakeOracle(spec, *nav_, ep, nullptr);
  ASSERT_TRUE(o.ok()) << o.status().ToString();
  EXPECT_EQ(*dynamic_cast<LawOracle&>(**o).TargetIndex(At(-0.1f, 0)), 4);
}

TEST_F(OpenRoom, LawTiesGoToTheHigherIndex) {
  const Vec3 goal = P(4, 0);
  // From (-1, 0) both side waypoints are sqrt(5) away and nearer the goal than the agent.
  std::vector<Vec3> w = {P(-3, 0), P(0, 2), P(0, -2), goal};
  EXPECT_EQ(*LawOracle(*nav_, w, goal).TargetIndex(At(-1, 0)), 2);
  std::swap(w[1], w[2]);
  EXPECT_EQ(*LawOracle(*nav_, w, goal).TargetIndex(At(-1, 0)), 2);
}

TEST_F(OpenRoom, LawFallsBackToTheLastWaypoint) {
  // Step-like waypoints ending 1 m short of the goal: past them, no waypoint is
  // nearer the goal than the agent, so the target is the last waypoint.
  std::vector<Vec3> w = {P(-4, 0), P(0, 0), P(3, 0)};
  LawOracle law(*nav_, w, P(4, 0));
  EXPECT_EQ(*law.TargetIndex(At(4.2f, 0)), 2);
  // Facing 10 degrees left of +x, the target (-x) is 170 degrees to the left.
  EXPECT_EQ(*law.Label(At(4.2f, 0, -80)), agent::Action::kTurnLeft);
  EXPECT_EQ(*law.Label(At(3.3f, 0)), agent::Action::kStop);  // within 0.5 m of the last waypoint
}

TEST_F(OpenRoom, LawTakesTheCallersGoalDistance) {
  const Vec3 goal = P(4, 0);
  LawOracle ends_at_goal(*nav_, {P(-4, 0), P(-1, 1), P(2, -1), goal}, goal);
  LawOracle ends_short(*nav_, {P(-4, 0), P(0, 0), P(3, 0)}, goal);
  // Given the true geodesic(pose, goal), every label is the one the oracle finds by itself.
  int compared = 0;
  for (int i = 0; i < 16; ++i)
    for (int j = 0; j < 11; ++j)
      for (float heading : {0.f, 100.f, -135.f}) {
        const float x = -5.25f + 0.7f * i, z = -3.5f + 0.7f * j;
        const Pose pose = At(x, z, heading);
        const float to_goal = nav_->GeodesicDistance(pose.position, goal);
        for (const LawOracle* o : {&ends_at_goal, &ends_short}) {
          ASSERT_EQ(*o->Label(pose, to_goal), *o->Label(pose)) << x << ", " << z << ", " << heading;
          ASSERT_EQ(*o->TargetIndex(pose, to_goal), *o->TargetIndex(pose));
          ++compared;
        }
      }
  EXPECT_EQ(compared, 16 * 11 * 3 * 2);
  // The given distance is what it uses: where the last waypoint is the goal it is also
  // the distance to the last waypoint (STOP within 0.5 m) ...
  EXPECT_EQ(*ends_at_goal.Label(At(-2, 0), 0.3f), agent::Action::kStop);
  // ... and where it is not, that distance is the navmesh's (3 m to go: no STOP).
  EXPECT_NE(*ends_short.Label(At(0, 0), 0.3f), agent::Action::kStop);
  EXPECT_EQ(*ends_short.TargetIndex(At(0, 0), 0.3f), 2);  // no waypoint nearer the goal than 0.3 m: the last
}

TEST_F(OpenRoom, NWaypointsSplitTheStepPathEvenly) {
  episodes::Episode ep;
  ep.start_position = P(0, 0);
  ep.goals = {{P(4, 0), 3.0f}};
  episodes::GroundTruth gt;
  for (int i = 0; i <= 16; ++i) gt.locations.push_back(P(0.25f * i, 0));
  auto w = NWaypoints(*nav_, ep, gt, 3);
  ASSERT_EQ(w.size(), 5u);
  for (int k = 0; k < 5; ++k) EXPECT_NEAR(w[k].x(), static_cast<float>(k), 1e-3) << k;
  auto spec = ParseOracle("law-3");
  ASSERT_TRUE(spec.ok());
  auto o = MakeOracle(*spec, *nav_, ep, &gt);
  ASSERT_TRUE(o.ok());
  EXPECT_EQ(dynamic_cast<LawOracle&>(**o).waypoints().size(), 5u);
  // law-step and law-N need the ground truth.
  EXPECT_EQ(MakeOracle(*spec, *nav_, ep, nullptr).status().code(), core::StatusCode::kNotFound);
}

TEST_F(OpenRoom, NWaypointsAreSpacedByGeodesicDistanceFromTheStart) {
  // A detour: up 2 m, across 2 m, back down to a goal 2 m from the start. By
  // arc length (6 m) #1's point would be the middle of the crossing (1, 2);
  // spaced by geodesic distance from the start (L = 2 m), it is the first
  // location 1 m from the start, (0, 1), as ../shared/DESIGN.md defines it.
  episodes::Episode ep;
  ep.start_position = P(0, 0);
  ep.goals = {{P(2, 0), 3.0f}};
  episodes::GroundTruth gt;
  for (int i = 0; i <= 8; ++i) gt.locations.push_back(P(0, 0.25f * i));
  for (int i = 1; i <= 8; ++i) gt.locations.push_back(P(0.25f * i, 2));
  for (int i = 1; i <= 8; ++i) gt.locations.push_back(P(2, 2 - 0.25f * i));
  auto w = NWaypoints(*nav_, ep, gt, 1);
  ASSERT_EQ(w.size(), 3u);
  EXPECT_LT((w[1] - P(0, 1)).norm(), 1e-3) << w[1].transpose();
  // #3 (spacing 0.5 m): in the path's order, each the first far enough.
  w = NWaypoints(*nav_, ep, gt, 3);
  ASSERT_EQ(w.size(), 5u);
  EXPECT_LT((w[1] - P(0, 0.5f)).norm(), 1e-3);
  EXPECT_LT((w[2] - P(0, 1.0f)).norm(), 1e-3);
  EXPECT_LT((w[3] - P(0, 1.5f)).norm(), 1e-3);
  EXPECT_LT((w[4] - P(2, 0)).norm(), 1e-3);  // the goal
}

TEST_F(OpenRoom, StepWaypointsEndAtTheGoal) {
  episodes::Episode ep;
  ep.start_position = P(0, 0);
  ep.goals = {{P(3, 0), 3.0f}};
  episodes::GroundTruth gt;
  for (int i = 0; i <= 10; ++i) gt.locations.push_back(P(0.25f * i, 0));  // stops 0.5 m short of the goal
  auto w = StepWaypoints(ep, gt);
  ASSERT_EQ(w.size(), 12u);
  EXPECT_LT((w.back() - ep.goal()).norm(), 1e-6);
  // So the step oracle stops within 0.5 m of the goal, as pano does (not of the last location, 1 m away).
  LawOracle o(*nav_, w, ep.goal());
  EXPECT_EQ(*o.Label(At(2.4f, 0, -90)), agent::Action::kMoveForward);
  EXPECT_EQ(*o.Label(At(2.6f, 0, -90)), agent::Action::kStop);
  gt.locations.push_back(ep.goal());  // a path that ends at the goal gets no second copy
  EXPECT_EQ(StepWaypoints(ep, gt).size(), 12u);
}

TEST_F(OpenRoom, ANearTargetMakesTheLabelHangOnSmallSidewaysShifts) {
  // Facing -z at the origin. A LAW target 0.6 m ahead: 0.2 m to either side it lies
  // atan(0.2 / 0.6) = 18.4 deg off the heading, beyond one turn (15 deg), so the
  // label turns; the goal 3.5 m ahead is 3.3 deg off there: forward all the same.
  const Vec3 goal = P(0, -3.5f);
  LawOracle near(*nav_, {P(0, -0.6f), goal}, goal);
  GoalOracle far(*nav_, goal);
  const Pose pose = At(0, 0);
  ASSERT_EQ(*near.Label(pose), agent::Action::kMoveForward);
  ASSERT_EQ(*far.Label(pose), agent::Action::kMoveForward);
  EXPECT_EQ(*near.Label(At(0.2f, 0)), agent::Action::kTurnLeft);
  EXPECT_EQ(LabelChangesSideways(near, *nav_, pose, agent::Action::kMoveForward, 0.2f), std::optional<bool>(true));
  EXPECT_EQ(LabelChangesSideways(far, *nav_, pose, agent::Action::kMoveForward, 0.2f), std::optional<bool>(false));
  // At 0.1 m the near target is 9.5 deg off: forward too.
  EXPECT_EQ(LabelChangesSideways(near, *nav_, pose, agent::Action::kMoveForward, 0.1f), std::optional<bool>(false));
  // Against the +x wall (inner face at x = 6, the navmesh 0.1 m inside it), a 0.5 m
  // shift to the right leaves the navmesh: only the left one counts.
  const Pose wall = At(5.85f, 0);
  GoalOracle along(*nav_, P(5.85f, -3.5f));
  EXPECT_EQ(LabelChangesSideways(along, *nav_, wall, agent::Action::kMoveForward, 0.5f), std::optional<bool>(false));
  // 20 m to either side is outside the 12 m room: nothing to compare.
  EXPECT_EQ(LabelChangesSideways(along, *nav_, pose, agent::Action::kMoveForward, 20.0f), std::nullopt);
}

TEST(Oracle, ParseNames) {
  EXPECT_EQ(ParseOracle("goal")->kind, OracleKind::kGoal);
  EXPECT_EQ(ParseOracle("law-pano")->kind, OracleKind::kLawPano);
  EXPECT_EQ(ParseOracle("law-step")->kind, OracleKind::kLawStep);
  EXPECT_EQ(ParseOracle("law-4")->n, 4);
  EXPECT_EQ(ParseOracle("law-4")->Name(), "law-4");
  for (const char* bad : {"law-0", "law-x", "law-4b", "shortest", ""})
    EXPECT_EQ(ParseOracle(bad).status().code(), core::StatusCode::kInvalidArgument) << bad;
  // law-N's N is bounded (a sender's N sizes the waypoint list): 1000 is the
  // largest taken; one more, and int's overflow, are refused by name.
  EXPECT_EQ(ParseOracle("law-1000")->n, kMaxLawWaypoints);
  for (const char* bad : {"law-1001", "law-2147483647", "law-2147483648", "law-99999999999999999999"}) {
    auto r = ParseOracle(bad);
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.status().message().find("1 <= N <= 1000"), std::string::npos) << r.status().message();
    EXPECT_NE(r.status().message().find(bad), std::string::npos) << r.status().message();
  }
}

TEST(Oracle, UnreachableGoalIsAnError) {
  scene::Mesh m;
  testing::AddFloor(&m, -5, -1, -1, 1);
  testing::AddFloor(&m, 1, -1, 5, 1);
  auto nav = std::move(nav::NavMesh::Build(m)).value();
  episodes::Episode ep;
  ep.episode_id = "7";
  ep.start_position = *nav->Snap({-3, 0, 0});
  ep.goals = {{*nav->Snap({3, 0, 0}), 3.0f}};
  ep.reference_path = {ep.start_position, ep.goal()};
  auto o = MakeOracle({OracleKind::kLawPano, 0}, *nav, ep, nullptr);
  EXPECT_EQ(o.status().code(), core::StatusCode::kUnavailable);
  EXPECT_NE(o.status().message().find("episode 7"), std::string::npos);
  nav::ShortestPathFollower f(*nav);
  EXPECT_FALSE(f.NextAction({ep.start_position, geometry::Quat::Identity()}, ep.goal()).ok());
}

}  // namespace
}  // namespace law::oracle
