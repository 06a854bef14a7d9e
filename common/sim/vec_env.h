// The one stepping engine: K simulators stepped together on a thread pool that
// lives as long as the VecEnv. Each slot holds the World of the episode it runs
// (Reset can move a slot to another scene), and observations land in contiguous
// batch buffers ([K, Hd, Wd] depth, [K, H, W, 3] RGB) allocated once, at the
// sensor sizes of the config (the policy's input sizes for an actor).
//
// Thread safety: one thread drives a VecEnv; its pool runs the per-env work.
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <vector>

#include "common/core/thread_pool.h"
#include "common/sim/simulator.h"

namespace law::sim {

class VecEnv {
 public:
  // `num_envs` empty slots: each gets its World at its first Reset.
  VecEnv(int num_envs, const SimConfig& config, int threads);
  // Slot k starts with worlds[k] (the same World may repeat).
  VecEnv(std::vector<std::shared_ptr<const World>> worlds, const SimConfig& config, int threads);

  int num_envs() const { return static_cast<int>(sims_.size()); }
  int num_threads() const { return pool_.size(); }
  const SimConfig& config() const { return config_; }
  // Starts an episode in the slot's current World / in `world`, and renders its
  // first view. Like StepOne, safe from ForEach's workers for distinct k.
  core::Status Reset(int env, const geometry::Pose& start);
  core::Status Reset(int env, std::shared_ptr<const World> world, const geometry::Pose& start);
  // Steps every environment whose entry in `active` is true (all if empty) and
  // renders the new views; returns the first error. Outcomes are in outcome(k).
  core::Status Step(const std::vector<Action>& actions, const std::vector<bool>& active = {});
  // Steps environment k alone and renders its view. Safe from ForEach's workers
  // for distinct k (it touches only k's simulator and its slice of the buffers), so
  // per-environment work and the step can share one pass over the pool.
  core::Status StepOne(int env, Action action);
  // Runs fn(k) for k in [0, num_envs) on the pool (e.g. labelling every slot).
  void ForEach(const std::function<void(int)>& fn) { pool_.ParallelFor(num_envs(), fn); }

  const StepOutcome& outcome(int env) const { return sims_[env]->last(); }
  const Simulator& sim(int env) const { return *sims_[env]; }
  const float* depth(int env) const { return depth_.data() + static_cast<size_t>(env) * depth_px_; }
  const uint8_t* rgb(int env) const { return rgb_.data() + static_cast<size_t>(env) * rgb_px_ * 3; }
  size_t depth_pixels() const { return depth_px_; }
  size_t rgb_pixels() const { return rgb_px_; }
  const std::vector<float>& depth_batch() const { return depth_; }
  const std::vector<uint8_t>& rgb_batch() const { return rgb_; }

 private:
  ObservationView View(int env);
  SimConfig config_;
  std::vector<std::optional<Simulator>> sims_;
  size_t depth_px_, rgb_px_;
  std::vector<float> depth_;
  std::vector<uint8_t> rgb_;
  std::vector<core::Status> status_;
  core::ThreadPool pool_;
};

}  // namespace law::sim
