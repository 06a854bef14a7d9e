#include "common/sim/simulator.h"

#include <cmath>

namespace law::sim {

using core::Status;

Simulator::Simulator(std::shared_ptr<const World> world, const SimConfig& config)
    : world_(std::move(world)),
      config_(config),
      turn_left_(geometry::QuatFromHeading(geometry::DegToRad(config.turn_angle_deg))),
      turn_right_(geometry::QuatFromHeading(-geometry::DegToRad(config.turn_angle_deg))) {}

render::CameraSpec DepthCamera(const SimConfig& config) {
  render::CameraSpec c = config.camera;
  if (config.depth_size > 0) c.width = c.height = config.depth_size;
  return c;
}

Status Simulator::Observe(ObservationView obs) const {
  float* depth = config_.render_depth ? obs.depth : nullptr;
  uint8_t* rgb = config_.render_rgb ? obs.rgb : nullptr;
  if (!depth && !rgb) return Status::Ok();
  const render::CameraSpec dcam = DepthCamera(config_);
  if (depth && rgb && (dcam.width != config_.camera.width || dcam.height != config_.camera.height)) {
    LAW_RETURN_IF_ERROR(world_->renderer().Render(pose_, dcam, depth, nullptr, nullptr, config_.trace_mode));
    depth = nullptr;
  }
  return world_->renderer().Render(pose_, depth ? dcam : config_.camera, depth, rgb, nullptr, config_.trace_mode);
}

Status Simulator::Reset(const geometry::Pose& start, ObservationView obs) {
  if (!geometry::IsFinite(start.position) || !geometry::IsFinite(start.rotation))
    return Status::InvalidArgument("reset: start pose is not finite (position {}, {}, {})", start.position.x(),
                                   start.position.y(), start.position.z());
  if (start.rotation.norm() < 1e-6f) return Status::InvalidArgument("reset: start rotation is a zero quaternion");
  LAW_ASSIGN_OR_RETURN(geometry::Vec3 snapped, world_->navmesh().Snap(start.position, 0.5f));
  pose_.position = snapped;
  pose_.rotation = start.rotation.normalized();
  last_ = StepOutcome{};
  started_ = true;
  return Observe(obs);
}

core::Result<StepOutcome> Simulator::Step(Action action, ObservationView obs) {
  if (!started_) return Status::InvalidArgument("step before reset");
  if (last_.done)
    return Status::InvalidArgument("step after the episode ended ({} steps, stopped={})", last_.steps, last_.stopped);
  StepOutcome out;
  out.steps = last_.steps + 1;
  switch (action) {
    case Action::kStop:
      out.stopped = true;
      break;
    case Action::kMoveForward: {
      geometry::Vec3 target = pose_.position + geometry::ForwardVector(pose_.rotation) * config_.forward_step;
      LAW_ASSIGN_OR_RETURN(nav::StepResult r, world_->navmesh().TryStep(pose_.position, target));
      pose_.position = r.position;
      out.collided = r.collided;
      break;
    }
    case Action::kTurnLeft:
      pose_.rotation = (pose_.rotation * turn_left_).normalized();
      break;
    case Action::kTurnRight:
      pose_.rotation = (pose_.rotation * turn_right_).normalized();
      break;
    default:
      return Status::InvalidArgument("unknown action id {}", static_cast<int>(action));
  }
  out.done = out.stopped || out.steps >= config_.max_steps;
  last_ = out;
  LAW_RETURN_IF_ERROR(Observe(obs));
  return out;
}

}  // namespace law::sim
