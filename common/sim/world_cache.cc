#include "common/sim/world_cache.h"

#include <filesystem>

namespace law::sim {

core::Result<std::shared_ptr<const World>> WorldCache::Get(const std::string& scene_id) {
  // Loads are rare (once per scene) and take the lock: two threads asking for the
  // same new scene must not build its navmesh twice.
  std::lock_guard<std::mutex> lock(mu_);
  auto it = worlds_.find(scene_id);
  if (it != worlds_.end()) return it->second;
  const std::string path = (std::filesystem::path(dir_) / scene_id).string();
  LAW_ASSIGN_OR_RETURN(auto w, World::Load(path, options_));
  worlds_.emplace(scene_id, w);
  return w;
}

}  // namespace law::sim
