#include "common/sim/vec_env.h"

namespace law::sim {

VecEnv::VecEnv(int num_envs, const SimConfig& config, int threads)
    : config_(config),
      sims_(static_cast<size_t>(std::max(0, num_envs))),
      depth_px_(static_cast<size_t>(DepthCamera(config).width) * DepthCamera(config).height),
      rgb_px_(static_cast<size_t>(config.camera.width) * config.camera.height),
      depth_(config.render_depth ? depth_px_ * sims_.size() : 0),
      rgb_(config.render_rgb ? rgb_px_ * sims_.size() * 3 : 0),
      status_(sims_.size()),
      pool_(threads) {}

VecEnv::VecEnv(std::vector<std::shared_ptr<const World>> worlds, const SimConfig& config, int threads)
    : VecEnv(static_cast<int>(worlds.size()), config, threads) {
  for (size_t k = 0; k < worlds.size(); ++k) sims_[k].emplace(std::move(worlds[k]), config_);
}

ObservationView VecEnv::View(int env) {
  ObservationView v;
  if (!depth_.empty()) v.depth = depth_.data() + static_cast<size_t>(env) * depth_px_;
  if (!rgb_.empty()) v.rgb = rgb_.data() + static_cast<size_t>(env) * rgb_px_ * 3;
  return v;
}

core::Status VecEnv::Reset(int env, const geometry::Pose& start) {
  if (env < 0 || env >= num_envs())
    return core::Status::InvalidArgument("env {} out of range [0, {})", env, num_envs());
  if (!sims_[env]) return core::Status::InvalidArgument("env {} has no world yet", env);
  return sims_[env]->Reset(start, View(env)).WithContext("env " + std::to_string(env));
}

core::Status VecEnv::Reset(int env, std::shared_ptr<const World> world, const geometry::Pose& start) {
  if (env < 0 || env >= num_envs())
    return core::Status::InvalidArgument("env {} out of range [0, {})", env, num_envs());
  if (!world) return core::Status::InvalidArgument("env {}: no world", env);
  if (!sims_[env] || &sims_[env]->world() != world.get()) sims_[env].emplace(std::move(world), config_);
  return Reset(env, start);
}

core::Status VecEnv::StepOne(int env, Action action) {
  if (env < 0 || env >= num_envs())
    return core::Status::InvalidArgument("env {} out of range [0, {})", env, num_envs());
  if (!sims_[env]) return core::Status::InvalidArgument("env {} has no world yet", env);
  auto r = sims_[env]->Step(action, View(env));
  return r.ok() ? core::Status::Ok() : r.status().WithContext("env " + std::to_string(env));
}

core::Status VecEnv::Step(const std::vector<Action>& actions, const std::vector<bool>& active) {
  if (static_cast<int>(actions.size()) != num_envs())
    return core::Status::InvalidArgument("got {} actions for {} environments", actions.size(), num_envs());
  pool_.ParallelFor(num_envs(), [&](int k) {
    const bool skip = (!active.empty() && !active[k]) || !sims_[k];
    status_[k] = skip ? core::Status::Ok() : StepOne(k, actions[k]);
  });
  for (const auto& s : status_)
    if (!s.ok()) return s;
  return core::Status::Ok();
}

}  // namespace law::sim
