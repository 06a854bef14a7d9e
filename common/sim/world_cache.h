// Resolves a dataset's scene_id to its World, loading each scene once and
// sharing it (read-only) between every simulator that uses it.
//
// Thread safety: Get may be called from many threads; a scene is loaded once
// (callers asking for a scene being loaded wait for it).
#pragma once

#include <map>
#include <memory>
#include <mutex>
#include <string>

#include "common/sim/world.h"

namespace law::sim {

class WorldCache {
 public:
  explicit WorldCache(std::string scenes_dir, WorldOptions options = {})
      : dir_(std::move(scenes_dir)), options_(std::move(options)) {}
  // The World of SCENES_DIR/scene_id; a failed load is reported (and retried next time).
  core::Result<std::shared_ptr<const World>> Get(const std::string& scene_id);

 private:
  std::string dir_;
  WorldOptions options_;
  std::mutex mu_;
  std::map<std::string, std::shared_ptr<const World>> worlds_;  // protected by mu_
};

}  // namespace law::sim
