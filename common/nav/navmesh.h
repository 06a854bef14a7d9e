// Navigation: a Recast navmesh built from a scene with habitat's defaults and
// Detour queries behind a pimpl (no Recast/Detour header leaks out).
//
// Thread safety: a NavMesh is immutable after construction; every query method
// may be called from any number of threads at once (each call borrows a Detour
// query object, with its path buffers, from an internal pool: GeodesicDistance
// allocates nothing).
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "common/agent/agent.h"
#include "common/core/rng.h"
#include "common/core/status.h"
#include "common/geometry/geometry.h"
#include "common/scene/mesh.h"

namespace law::nav {

using geometry::Vec3;

// habitat-sim's NavMeshSettings defaults.
struct NavMeshSettings {
  float cell_size = 0.05f;
  float cell_height = 0.2f;
  float agent_height = agent::kHeight;
  float agent_radius = agent::kRadius;
  float agent_max_climb = 0.2f;
  float agent_max_slope = 45.0f;  // degrees
  float region_min_size = 20.0f;
  float region_merge_size = 20.0f;
  float edge_max_len = 12.0f;
  float edge_max_error = 1.3f;
  float verts_per_poly = 6.0f;
  float detail_sample_dist = 6.0f;
  float detail_sample_max_error = 1.0f;
  bool filter_low_hanging_obstacles = true;
  bool filter_ledge_spans = true;
  bool filter_walkable_low_height_spans = true;

  // CRC of every field, stored in the cache so changed settings force a rebuild.
  uint32_t Hash() const;
};

struct StepResult {
  Vec3 position;  // where the agent ends, on the navmesh
  bool collided;  // the move was shortened by a wall (slid or stopped)
};

class NavMesh {
 public:
  ~NavMesh();
  NavMesh(const NavMesh&) = delete;
  NavMesh& operator=(const NavMesh&) = delete;

  // Builds from triangles. Unavailable if nothing in the scene is walkable.
  static core::Result<std::unique_ptr<NavMesh>> Build(const scene::Mesh& mesh, const NavMeshSettings& settings = {});
  // Loads `cache_path` if it was built from the same scene bytes (`scene_crc`)
  // and settings; otherwise builds and rewrites it. `rebuilt`, if given, says which.
  static core::Result<std::unique_ptr<NavMesh>> LoadOrBuild(const scene::Mesh& mesh, uint32_t scene_crc,
                                                            const std::string& cache_path,
                                                            const NavMeshSettings& settings = {},
                                                            bool* rebuilt = nullptr);
  // "dir/house.glb" -> "dir/house.navmesh".
  static std::string CachePathFor(const std::string& scene_path);

  // Serialized form (header with CRCs + Detour tile data).
  std::string Serialize(uint32_t scene_crc) const;
  static core::Result<std::unique_ptr<NavMesh>> Deserialize(const std::string& bytes, uint32_t expect_scene_crc,
                                                            const NavMeshSettings& settings, const std::string& origin);

  // Nearest point on the navmesh within `max_distance` (horizontal) and 2 m
  // vertically; NotFound if there is none. InvalidArgument on NaN.
  core::Result<Vec3> Snap(const Vec3& p, float max_distance = 2.0f) const;
  // True if `p` lies over the navmesh within `max_y_delta` of its surface.
  bool IsNavigable(const Vec3& p, float max_y_delta = 0.5f) const;
  // Length of the shortest path (snapped endpoints); INFINITY when unreachable,
  // off the navmesh, or NaN.
  float GeodesicDistance(const Vec3& a, const Vec3& b) const;
  // Corner points of the shortest path from a to b (both snapped), a first and b last.
  core::Result<std::vector<Vec3>> ShortestPath(const Vec3& a, const Vec3& b) const;
  // Moves from `from` towards `to` along the surface, sliding along walls.
  core::Result<StepResult> TryStep(const Vec3& from, const Vec3& to) const;
  // Uniform (by area) random point on the largest island.
  Vec3 RandomNavigablePoint(core::Rng& rng) const;
  // Island (connected component) of the point, -1 off the navmesh. Islands are
  // numbered by decreasing area: 0 is the largest. Areas are horizontal (x-z), m^2.
  int IslandId(const Vec3& p) const;
  int num_islands() const;
  float IslandArea(int island) const;
  int num_polygons() const;
  // Triangles of the detail mesh (for drawing), as consecutive vertex triples.
  std::vector<Vec3> Triangles() const;
  geometry::Aabb Bounds() const;

 private:
  struct Impl;
  explicit NavMesh(std::unique_ptr<Impl> impl);
  static core::Result<std::unique_ptr<Impl>> ImplFromTileData(std::vector<uint8_t> data, const std::string& origin);
  std::unique_ptr<Impl> impl_;
  uint32_t settings_hash_ = 0;  // of the settings this navmesh was built with
};

}  // namespace law::nav
