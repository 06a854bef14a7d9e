#include "common/nav/follower.h"

#include <cmath>

namespace law::nav {

using agent::Action;

ShortestPathFollower::ShortestPathFollower(const NavMesh& nav, float radius, float turn_angle_deg)
    : nav_(nav), radius_(radius), turn_angle_(geometry::DegToRad(turn_angle_deg)) {}

core::Result<Action> ShortestPathFollower::NextAction(const geometry::Pose& pose, const Vec3& target) const {
  LAW_ASSIGN_OR_RETURN(std::vector<Vec3> path, nav_.ShortestPath(pose.position, target));
  float length = 0;
  for (size_t i = 1; i < path.size(); ++i) length += (path[i] - path[i - 1]).norm();
  if (length <= radius_) return Action::kStop;
  // The first corner that is not (horizontally) where the agent stands.
  Vec3 next = path.back();
  for (size_t i = 1; i < path.size(); ++i) {
    Vec3 d = path[i] - pose.position;
    if (d.x() * d.x() + d.z() * d.z() > 1e-6f) {
      next = path[i];
      break;
    }
  }
  const float want = geometry::HeadingOfDirection(next - pose.position);
  const float have = geometry::HeadingFromQuat(pose.rotation);
  const float delta = geometry::WrapAngle(want - have);
  if (std::fabs(delta) <= turn_angle_ + 1e-4f) return Action::kMoveForward;
  return delta > 0 ? Action::kTurnLeft : Action::kTurnRight;
}

}  // namespace law::nav
