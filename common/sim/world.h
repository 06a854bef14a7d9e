// A World bundles what every simulator of one scene shares, read-only: the
// scene, its navmesh (cached on disk next to the scene) and its renderer.
#pragma once

#include <memory>
#include <string>

#include "common/nav/navmesh.h"
#include "common/render/renderer.h"
#include "common/scene/gltf_io.h"
#include "common/scene/scene.h"

namespace law::sim {

struct WorldOptions {
  scene::LoadOptions load;
  nav::NavMeshSettings navmesh;
  bool use_navmesh_cache = true;  // read/write SCENE.navmesh beside the scene
};

class World {
 public:
  // Loads a .glb/.gltf scene and builds (or loads the cached) navmesh.
  static core::Result<std::shared_ptr<const World>> Load(const std::string& scene_path,
                                                         const WorldOptions& options = {});
  // From a scene in memory (no cache).
  static core::Result<std::shared_ptr<const World>> FromScene(scene::Scene scene,
                                                              const nav::NavMeshSettings& settings = {});

  const scene::Scene& scene() const { return scene_; }
  const nav::NavMesh& navmesh() const { return *nav_; }
  const render::Renderer& renderer() const { return *renderer_; }
  const std::string& path() const { return path_; }

 private:
  World() = default;
  std::string path_;
  scene::Scene scene_;
  std::unique_ptr<nav::NavMesh> nav_;
  std::unique_ptr<render::Renderer> renderer_;
};

}  // namespace law::sim
