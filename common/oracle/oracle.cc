#include "common/oracle/oracle.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "common/core/text.h"

namespace law::oracle {

using core::Result;
using core::Status;

std::string OracleSpec::Name() const {
  switch (kind) {
    case OracleKind::kGoal:
      return "goal";
    case OracleKind::kLawPano:
      return "law-pano";
    case OracleKind::kLawStep:
      return "law-step";
    case OracleKind::kLawN:
      return "law-" + std::to_string(n);
  }
  return "?";
}

namespace {
Status Unknown(const std::string& name) {
  return Status::InvalidArgument("unknown oracle '{}' (goal, law-pano, law-step or law-N with 1 <= N <= {})",
                                 core::Printable(name, 80), kMaxLawWaypoints);
}
}  // namespace

Result<OracleSpec> ParseOracle(const std::string& name) {
  OracleSpec s;
  if (name == "goal")
    s.kind = OracleKind::kGoal;
  else if (name == "law-pano")
    s.kind = OracleKind::kLawPano;
  else if (name == "law-step")
    s.kind = OracleKind::kLawStep;
  else if (name.rfind("law-", 0) == 0) {
    s.kind = OracleKind::kLawN;
    try {
      size_t used = 0;
      s.n = std::stoi(name.substr(4), &used);
      if (used != name.size() - 4 || s.n < 1 || s.n > kMaxLawWaypoints) throw std::invalid_argument(name);
    } catch (...) {
      s.n = 0;
    }
    if (s.n == 0) return Unknown(name);
  } else {
    return Unknown(name);
  }
  return s;
}

GoalOracle::GoalOracle(const nav::NavMesh& nav, const Vec3& goal, float stop_radius)
    : follower_(nav, stop_radius), goal_(goal) {}

Result<agent::Action> GoalOracle::Label(const Pose& pose) const { return follower_.NextAction(pose, goal_); }

LawOracle::LawOracle(const nav::NavMesh& nav, std::vector<Vec3> waypoints, const Vec3& goal, float stop_radius,
                     float lookahead)
    : follower_(nav),
      nav_(nav),
      waypoints_(std::move(waypoints)),
      goal_(goal),
      stop_radius_(stop_radius),
      lookahead_(lookahead) {
  waypoint_to_goal_.reserve(waypoints_.size());
  for (const auto& w : waypoints_) waypoint_to_goal_.push_back(nav_.GeodesicDistance(w, goal_));
}

Result<int> LawOracle::TargetIndex(const Pose& pose) const {
  return TargetIndex(pose, nav_.GeodesicDistance(pose.position, goal_));
}

Result<int> LawOracle::TargetIndex(const Pose& pose, float agent_to_goal) const {
  if (waypoints_.empty()) return Status::InvalidArgument("LAW oracle has no waypoints");
  const Vec3& p = pose.position;
  const int last = static_cast<int>(waypoints_.size()) - 1;
  // Every waypoint set ends at the goal (PanoWaypoints' reference_path may end beside it).
  const float to_last = waypoints_[last] == goal_ ? agent_to_goal : nav_.GeodesicDistance(p, waypoints_[last]);
  if (to_last <= stop_radius_) return -1;
  if (!std::isfinite(agent_to_goal))
    return Status::Unavailable("goal ({:.2f}, {:.2f}, {:.2f}) is unreachable from ({:.2f}, {:.2f}, {:.2f})", goal_.x(),
                               goal_.y(), goal_.z(), p.x(), p.y(), p.z());
  // Candidates by increasing Euclidean distance: geodesic >= Euclidean, so the
  // search stops once the straight-line distance exceeds the best geodesic found.
  thread_local std::vector<std::pair<float, int>> order;
  order.clear();
  for (int i = 0; i <= last; ++i)
    if (agent_to_goal > waypoint_to_goal_[i]) order.emplace_back((waypoints_[i] - p).norm(), i);
  std::sort(order.begin(), order.end());
  float best = INFINITY;
  int best_i = -1;
  for (const auto& [euclid, i] : order) {
    if (euclid > best + 1e-5f) break;
    float g = nav_.GeodesicDistance(p, waypoints_[i]);
    if (g <= lookahead_ || !std::isfinite(g)) continue;
    if (g < best - 1e-5f || (std::fabs(g - best) <= 1e-5f && i > best_i)) {
      best = g;
      best_i = i;
    }
  }
  return best_i >= 0 ? best_i : last;
}

Result<Vec3> LawOracle::Target(const Pose& pose) const {
  LAW_ASSIGN_OR_RETURN(int i, TargetIndex(pose));
  return waypoints_[i < 0 ? waypoints_.size() - 1 : i];
}

Result<agent::Action> LawOracle::Label(const Pose& pose) const {
  return Label(pose, nav_.GeodesicDistance(pose.position, goal_));
}

Result<agent::Action> LawOracle::Label(const Pose& pose, float to_goal) const {
  LAW_ASSIGN_OR_RETURN(int i, TargetIndex(pose, to_goal));
  if (i < 0) return agent::Action::kStop;
  return follower_.NextAction(pose, waypoints_[i]);
}

std::vector<Vec3> PanoWaypoints(const episodes::Episode& ep) { return ep.reference_path; }

std::vector<Vec3> StepWaypoints(const episodes::Episode& ep, const episodes::GroundTruth& gt) {
  std::vector<Vec3> out = gt.locations;
  if (out.empty() || (out.back() - ep.goal()).norm() > 1e-3f) out.push_back(ep.goal());
  return out;
}

std::vector<Vec3> NWaypoints(const nav::NavMesh& nav, const episodes::Episode& ep, const episodes::GroundTruth& gt,
                             int n) {
  const auto& path = gt.locations;
  std::vector<Vec3> out = {ep.start_position};
  if (!path.empty()) {
    const float L = nav.GeodesicDistance(ep.start_position, ep.goal());
    size_t j = 0;  // the next location that may be picked: the points keep the path's order
    for (int k = 1; k <= n; ++k) {
      const float s = std::isfinite(L) ? L * static_cast<float>(k) / static_cast<float>(n + 1) : 0.0f;
      while (j + 1 < path.size() && !(nav.GeodesicDistance(ep.start_position, path[j]) >= s)) ++j;
      out.push_back(path[j]);
    }
  }
  out.push_back(ep.goal());
  return out;
}

std::optional<bool> LabelChangesSideways(const Oracle& oracle, const nav::NavMesh& nav, const Pose& pose,
                                         agent::Action label, float shift) {
  Vec3 right = geometry::ForwardVector(pose.rotation).cross(Vec3::UnitY());  // horizontal by construction
  if (right.norm() < 1e-6f) return std::nullopt;
  right.normalize();
  std::optional<bool> changed;
  for (float side : {-shift, shift}) {
    const Vec3 want = pose.position + side * right;
    auto on = nav.Snap(want, 0.5f);
    if (!on.ok() || ((*on - want).cwiseProduct(Vec3(1, 0, 1))).norm() > 0.05f) continue;
    auto there = oracle.Label(Pose{*on, pose.rotation});
    if (!there.ok()) continue;  // e.g. a patch of navmesh the goal cannot be reached from
    changed = changed.value_or(false) || *there != label;
  }
  return changed;
}

Result<std::unique_ptr<Oracle>> MakeOracle(const OracleSpec& spec, const nav::NavMesh& nav, const episodes::Episode& ep,
                                           const episodes::GroundTruth* gt) {
  if (ep.goals.empty()) return Status::InvalidArgument("episode {} has no goal", ep.episode_id);
  const Vec3 goal = ep.goal();
  if (!std::isfinite(nav.GeodesicDistance(ep.start_position, goal)))
    return Status::Unavailable("episode {}: goal ({:.2f}, {:.2f}, {:.2f}) is unreachable from the start", ep.episode_id,
                               goal.x(), goal.y(), goal.z());
  auto need_gt = [&]() -> Status {
    if (!gt || gt->locations.empty())
      return Status::NotFound("episode {}: oracle {} needs the ground-truth locations", ep.episode_id, spec.Name());
    return Status::Ok();
  };
  switch (spec.kind) {
    case OracleKind::kGoal:
      return std::unique_ptr<Oracle>(new GoalOracle(nav, goal, spec.stop_radius));
    case OracleKind::kLawPano:
      if (ep.reference_path.empty())
        return Status::NotFound("episode {}: no reference_path for law-pano", ep.episode_id);
      return std::unique_ptr<Oracle>(new LawOracle(nav, PanoWaypoints(ep), goal, spec.stop_radius, spec.lookahead));
    case OracleKind::kLawStep:
      LAW_RETURN_IF_ERROR(need_gt());
      return std::unique_ptr<Oracle>(
          new LawOracle(nav, StepWaypoints(ep, *gt), goal, spec.stop_radius, spec.lookahead));
    case OracleKind::kLawN:
      LAW_RETURN_IF_ERROR(need_gt());
      return std::unique_ptr<Oracle>(
          new LawOracle(nav, NWaypoints(nav, ep, *gt, spec.n), goal, spec.stop_radius, spec.lookahead));
  }
  return Status::Internal("unhandled oracle kind");
}

}  // namespace law::oracle
