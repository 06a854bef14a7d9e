// The VLN-CE agent in a World: STOP, MOVE_FORWARD 0.25 m (sliding along walls),
// TURN_LEFT / TURN_RIGHT 15 degrees, at most 500 steps an episode; RGB-D from
// the sensor 1.25 m above the agent's base, written into caller-owned buffers.
#pragma once

#include <cstdint>
#include <memory>

#include "common/agent/agent.h"
#include "common/render/renderer.h"
#include "common/sim/world.h"

namespace law::sim {

using agent::Action;

struct SimConfig {
  render::CameraSpec camera;                 // the RGB sensor, and the depth sensor unless depth_size is set
  int depth_size = 0;                        // > 0: a square depth sensor of this size (the policy's depth input)
  float forward_step = agent::kForwardStep;  // metres
  float turn_angle_deg = agent::kTurnAngleDeg;
  int max_steps = agent::kMaxSteps;
  bool render_rgb = true;
  bool render_depth = true;
  render::TraceMode trace_mode = render::TraceMode::kAuto;
};

// Where a step's observation goes: depth DepthWidth*DepthHeight floats, rgb
// width*height*3 bytes; null pointers skip that sensor.
struct ObservationView {
  float* depth = nullptr;
  uint8_t* rgb = nullptr;
};

// The depth sensor's camera (the RGB camera unless depth_size is set).
render::CameraSpec DepthCamera(const SimConfig& config);

struct StepOutcome {
  bool collided = false;  // MOVE_FORWARD was shortened by an obstacle
  bool stopped = false;   // STOP was called
  bool done = false;      // stopped, or max_steps reached
  int steps = 0;          // actions taken in this episode
};

class Simulator {
 public:
  Simulator(std::shared_ptr<const World> world, const SimConfig& config);

  // Starts an episode at `start` (position snapped to the navmesh). Errors on a
  // NaN pose or a position farther than 0.5 m from the navmesh.
  core::Status Reset(const geometry::Pose& start, ObservationView obs = {});
  // Takes one action and renders the new view. Errors after the episode is done.
  core::Result<StepOutcome> Step(Action action, ObservationView obs = {});
  core::Status Observe(ObservationView obs) const;

  const geometry::Pose& pose() const { return pose_; }
  const StepOutcome& last() const { return last_; }
  const World& world() const { return *world_; }
  const SimConfig& config() const { return config_; }

 private:
  std::shared_ptr<const World> world_;
  SimConfig config_;
  geometry::Quat turn_left_, turn_right_;
  geometry::Pose pose_;
  StepOutcome last_;
  bool started_ = false;
};

}  // namespace law::sim
