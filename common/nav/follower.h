// The greedy shortest-path follower (habitat keeps its own beside the
// pathfinder): if the geodesic distance to the target is <= radius, STOP
// (arrived); else if the heading to the navmesh path's next corner is within one
// turn angle, MOVE_FORWARD; else turn towards it.
#pragma once

#include "common/agent/agent.h"
#include "common/core/status.h"
#include "common/nav/navmesh.h"

namespace law::nav {

class ShortestPathFollower {
 public:
  explicit ShortestPathFollower(const NavMesh& nav, float radius = agent::kGoalRadius,
                                float turn_angle_deg = agent::kTurnAngleDeg);
  // Unavailable if the target cannot be reached from the pose.
  core::Result<agent::Action> NextAction(const geometry::Pose& pose, const Vec3& target) const;

 private:
  const NavMesh& nav_;
  float radius_;
  float turn_angle_;
};

}  // namespace law::nav
