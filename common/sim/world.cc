#include "common/sim/world.h"

#include "common/core/fileio.h"

namespace law::sim {
namespace {

// A scene thinner than one navmesh cell along a horizontal axis (x or z) has no
// floor: it is a vertical sheet, typically a z-up file read with y up (a plane in
// x-y). Says so, with the up axis that would lay it flat, before Recast reports a
// "4000x0 cell grid".
core::Status CheckNotFlat(const scene::Mesh& mesh, const std::string& path, char up_axis, float cell_size) {
  const geometry::Aabb b = mesh.Bounds();
  if (b.Empty()) return core::Status::Ok();
  const geometry::Vec3 size = b.Size();
  const char* axes = "xyz";
  for (int a : {0, 2}) {
    if (size[a] >= cell_size) continue;
    std::string hint;
    if (a == 0) {
      hint = "no up axis lays a sheet in the y-z plane flat (--up-axis takes y or z only)";
    } else if (up_axis == 'y') {
      hint = "if the file is z-up (Matterport3D/HM3D exports, a plane in x-y), load it with --up-axis z";
    } else {
      hint = "with --up-axis z the file's y became the vertical; it looks y-up: drop --up-axis z (the default is y)";
    }
    return core::Status::InvalidArgument(
        "{}: the scene is flat along {} ({:.3f} x {:.3f} x {:.3f} m in x, y, z: under one {} m navmesh cell along {}); "
        "read with {} up it is a vertical sheet with no floor to walk on; {}",
        path, axes[a], size.x(), size.y(), size.z(), cell_size, axes[a], up_axis, hint);
  }
  return core::Status::Ok();
}

}  // namespace

core::Result<std::shared_ptr<const World>> World::Load(const std::string& scene_path, const WorldOptions& options) {
  LAW_ASSIGN_OR_RETURN(scene::Scene s, scene::LoadScene(scene_path, options.load));
  LAW_RETURN_IF_ERROR(CheckNotFlat(s.mesh, scene_path, options.load.up_axis, options.navmesh.cell_size));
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
