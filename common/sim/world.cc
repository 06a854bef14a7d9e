#include "common/sim/world.h"

#include "common/core/fileio.h"

namespace law::sim {

core::Result<std::shared_ptr<const World>> World::Load(const std::string& scene_path, const WorldOptions& options) {
  LAW_ASSIGN_OR_RETURN(scene::Scene s, scene::LoadScene(scene_path, options.load));
  std::shared_ptr<World> w(new World());
  w->path_ = scene_path;
  w->scene_ = std::move(s);
  if (options.use_navmesh_cache) {
    LAW_ASSIGN_OR_RETURN(std::string bytes, core::ReadFile(scene_path));
    // The up axis changes the geometry the navmesh is built from: fold it into the key.
    uint32_t crc = core::Crc32(std::string_view(&options.load.up_axis, 1), core::Crc32(bytes));
    auto nav = nav::NavMesh::LoadOrBuild(w->scene_.mesh, crc, nav::NavMesh::CachePathFor(scene_path), options.navmesh);
    if (!nav.ok()) return nav.status().WithContext(scene_path);
    w->nav_ = std::move(nav).value();
  } else {
    auto nav = nav::NavMesh::Build(w->scene_.mesh, options.navmesh);
    if (!nav.ok()) return nav.status().WithContext(scene_path);
    w->nav_ = std::move(nav).value();
  }
  LAW_ASSIGN_OR_RETURN(w->renderer_, render::Renderer::Create(w->scene_.mesh));
  return std::shared_ptr<const World>(std::move(w));
}

core::Result<std::shared_ptr<const World>> World::FromScene(scene::Scene scene, const nav::NavMeshSettings& settings) {
  std::shared_ptr<World> w(new World());
  w->scene_ = std::move(scene);
  LAW_ASSIGN_OR_RETURN(w->nav_, nav::NavMesh::Build(w->scene_.mesh, settings));
  LAW_ASSIGN_OR_RETURN(w->renderer_, render::Renderer::Create(w->scene_.mesh));
  return std::shared_ptr<const World>(std::move(w));
}

}  // namespace law::sim
