#include "common/sim/vec_env.h"

namespace law::sim {

VecEnv::VecEnv(std::vector<std::shared_ptr<const World>> worlds, const SimConfig& config, int threads)
    : frame_px_(static_cast<size_t>(config.camera.width) * config.camera.height),
      depth_(config.render_depth ? frame_px_ * worlds.size() : 0),
      rgb_(config.render_rgb ? frame_px_ * worlds.size() * 3 : 0),
      status_(worlds.size()),
      pool_(threads) {
  sims_.reserve(worlds.size());
  for (auto& w : worlds) sims_.emplace_back(std::move(w), config);
}

ObservationView VecEnv::View(int env) {
  ObservationView v;
  if (!depth_.empty()) v.depth = depth_.data() + static_cast<size_t>(env) * frame_px_;
  if (!rgb_.empty()) v.rgb = rgb_.data() + static_cast<size_t>(env) * frame_px_ * 3;
  return v;
}

core::Status VecEnv::Reset(int env, const geometry::Pose& start) {
  if (env < 0 || env >= num_envs()) return core::Status::InvalidArgument("env {} out of range [0, {})", env, num_envs());
  return sims_[env].Reset(start, View(env)).WithContext("env " + std::to_string(env));
}

core::Status VecEnv::Step(const std::vector<Action>& actions, const std::vector<bool>& active) {
  if (static_cast<int>(actions.size()) != num_envs())
    return core::Status::InvalidArgument("got {} actions for {} environments", actions.size(), num_envs());
  pool_.ParallelFor(num_envs(), [&](int k) {
    if (!active.empty() && !active[k]) {
      status_[k] = core::Status::Ok();
      return;
    }
    auto r = sims_[k].Step(actions[k], View(k));
    status_[k] = r.ok() ? core::Status::Ok() : r.status().WithContext("env " + std::to_string(k));
  });
  for (const auto& s : status_)
    if (!s.ok()) return s;
  return core::Status::Ok();
}

}  // namespace law::sim
