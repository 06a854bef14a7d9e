// Expert policies that label states: the goal oracle and the LAW
// (language-aligned waypoint) oracle with waypoint sets pano, step and #N,
// exactly as ../shared/DESIGN.md section 4 states; both steer with the
// shortest-path follower of common/nav.
//
// Oracles hold no memory between steps: the label of a state depends only on
// the agent's pose and the episode. Per-episode constants (geodesic distance of
// every waypoint to the goal) are computed once in the constructor.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/core/status.h"
#include "common/episodes/episode.h"
#include "common/nav/follower.h"

namespace law::oracle {

using geometry::Pose;
using geometry::Vec3;

// Which expert labels the states (the paper's supervision signals).
enum class OracleKind { kGoal, kLawPano, kLawStep, kLawN };

// law-N's largest N: more waypoints than an episode has steps (max_steps 500)
// would add nothing, and an N a sender chose must not size an allocation.
inline constexpr int kMaxLawWaypoints = 1000;

struct OracleSpec {
  OracleKind kind = OracleKind::kGoal;
  int n = 4;  // for kLawN: N interior waypoints, 1..kMaxLawWaypoints
  // STOP once the final target (the goal, or the LAW oracle's last waypoint) is
  // within this geodesic distance: VLN-CE's goal radius, 0.5 m (DESIGN.md); a
  // training choice when set otherwise (dagger.stop_radius). Not in Name().
  float stop_radius = agent::kGoalRadius;
  // LAW's candidates: waypoints farther from the agent than this (geodesic): 0.5 m
  // in LAW's rule (DESIGN.md); a training choice when set otherwise
  // (dagger.law_lookahead). The goal oracle has none. Not in Name().
  float lookahead = agent::kGoalRadius;
  std::string Name() const;  // "goal", "law-pano", "law-step", "law-4"
};
// Parses "goal", "law-pano", "law-step", "law-N" (N >= 1).
core::Result<OracleSpec> ParseOracle(const std::string& name);

class Oracle {
 public:
  virtual ~Oracle() = default;
  // The expert action at `pose`; STOP once the oracle's final target is within its
  // stop radius (0.5 m unless set otherwise).
  virtual core::Result<agent::Action> Label(const Pose& pose) const = 0;
  // The same, given geodesic(pose, goal) that the caller has computed anyway (the
  // collector does, for the progress target): the LAW oracle needs that distance
  // and takes it instead of asking the navmesh again; the goal oracle ignores it.
  virtual core::Result<agent::Action> Label(const Pose& pose, float to_goal) const {
    (void)to_goal;
    return Label(pose);
  }
  // The point the oracle steers to from `pose` (for drawing and tests).
  virtual core::Result<Vec3> Target(const Pose& pose) const = 0;
};

// Follower towards the goal; STOP within stop_radius (0.5 m) of it.
class GoalOracle : public Oracle {
 public:
  GoalOracle(const nav::NavMesh& nav, const Vec3& goal, float stop_radius = agent::kGoalRadius);
  core::Result<agent::Action> Label(const Pose& pose) const override;
  core::Result<Vec3> Target(const Pose&) const override { return goal_; }

 private:
  nav::ShortestPathFollower follower_;
  Vec3 goal_;
};

// LAW: candidates are the waypoints w with geodesic(agent, w) > lookahead (0.5 m)
// and geodesic(agent, goal) > geodesic(w, goal); the target is the candidate
// nearest the agent (geodesic; ties go to the higher index), or the last waypoint
// when there is none. STOP within stop_radius (0.5 m) of the last waypoint.
class LawOracle : public Oracle {
 public:
  LawOracle(const nav::NavMesh& nav, std::vector<Vec3> waypoints, const Vec3& goal,
            float stop_radius = agent::kGoalRadius, float lookahead = agent::kGoalRadius);
  core::Result<agent::Action> Label(const Pose& pose) const override;
  core::Result<agent::Action> Label(const Pose& pose, float to_goal) const override;
  core::Result<Vec3> Target(const Pose& pose) const override;
  const std::vector<Vec3>& waypoints() const { return waypoints_; }
  // Index of the target waypoint from `pose`, or -1 when the agent is within the stop
  // radius of the last waypoint (STOP); `to_goal` is geodesic(pose, goal).
  core::Result<int> TargetIndex(const Pose& pose) const;
  core::Result<int> TargetIndex(const Pose& pose, float to_goal) const;

 private:
  nav::ShortestPathFollower follower_;
  const nav::NavMesh& nav_;
  std::vector<Vec3> waypoints_;
  Vec3 goal_;
  std::vector<float> waypoint_to_goal_;  // geodesic(w, goal), fixed per episode
  float stop_radius_;
  float lookahead_;
};

// Waypoint sets, each ending at the goal. pano: the reference_path (which ends
// there). step: the gt locations, then the goal (the dense path stops up to the
// goal radius short of it: without the goal the step oracle would STOP up to
// 1 m away, where pano and #N stop within 0.5 m; docs/RESULTS.md, "LAW step").
// #N: start, N gt locations at geodesic distances k L / (N + 1) from the start
// (L = geodesic start -> goal; the first location, after the previous one,
// at least that far), goal (../shared/DESIGN.md section 4).
std::vector<Vec3> PanoWaypoints(const episodes::Episode& ep);
std::vector<Vec3> StepWaypoints(const episodes::Episode& ep, const episodes::GroundTruth& gt);
std::vector<Vec3> NWaypoints(const nav::NavMesh& nav, const episodes::Episode& ep, const episodes::GroundTruth& gt,
                             int n);

// How much a label hangs on where exactly the agent stands: whether the oracle's
// label at the pose moved `shift` metres to the agent's left, or to its right
// (same heading), differs from `label`, its label at `pose`. Only shifted points
// on the navmesh (snapped within 5 cm) from which the oracle can label count;
// nullopt when neither does.
std::optional<bool> LabelChangesSideways(const Oracle& oracle, const nav::NavMesh& nav, const Pose& pose,
                                         agent::Action label, float shift);

// The oracle `spec` for an episode (gt needed for law-step and law-N).
core::Result<std::unique_ptr<Oracle>> MakeOracle(const OracleSpec& spec, const nav::NavMesh& nav,
                                                 const episodes::Episode& ep, const episodes::GroundTruth* gt);

}  // namespace law::oracle
