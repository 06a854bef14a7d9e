// K simulators stepped together on a thread pool; observations land in
// contiguous batch buffers ([K, H, W] depth, [K, H, W, 3] RGB) allocated once.
#pragma once

#include <memory>
#include <vector>

#include "common/core/thread_pool.h"
#include "common/sim/simulator.h"

namespace law::sim {

class VecEnv {
 public:
  // `worlds` has one entry per environment (the same World may repeat).
  VecEnv(std::vector<std::shared_ptr<const World>> worlds, const SimConfig& config, int threads);

  int num_envs() const { return static_cast<int>(sims_.size()); }
  int num_threads() const { return pool_.size(); }
  core::Status Reset(int env, const geometry::Pose& start);
  // Steps every environment whose entry in `active` is true (all if empty);
  // returns the first error. Outcomes are in outcome(k).
  core::Status Step(const std::vector<Action>& actions, const std::vector<bool>& active = {});

  const StepOutcome& outcome(int env) const { return sims_[env].last(); }
  const Simulator& sim(int env) const { return sims_[env]; }
  const float* depth(int env) const { return depth_.data() + static_cast<size_t>(env) * frame_px_; }
  const uint8_t* rgb(int env) const { return rgb_.data() + static_cast<size_t>(env) * frame_px_ * 3; }
  const std::vector<float>& depth_batch() const { return depth_; }
  const std::vector<uint8_t>& rgb_batch() const { return rgb_; }

 private:
  ObservationView View(int env);
  std::vector<Simulator> sims_;
  size_t frame_px_;
  std::vector<float> depth_;
  std::vector<uint8_t> rgb_;
  std::vector<core::Status> status_;
  core::ThreadPool pool_;
};

}  // namespace law::sim
