// Furniture: the box shapes of each object category and their placement in a
// room by room type, keeping every doorway reachable from every other.
#pragma once

#include <vector>

#include "common/core/rng.h"
#include "common/scene/mesh.h"
#include "common/scene/semantics.h"

namespace law::scene {

// Interior of a room (inside the wall faces) and the doorway centres on its walls.
struct RoomInterior {
  int room_id = 0;
  RoomType type = RoomType::kHallway;
  float x0 = 0, z0 = 0, x1 = 0, z1 = 0;  // interior rectangle
  float floor_y = 0;
  std::vector<geometry::Vec3> doors;  // doorway centres (on the wall line)
};

// Places objects for the room's type; appends their triangles to `mesh` and
// their records (ids from objects->size()) to `objects`.
void FurnishRoom(const RoomInterior& room, core::Rng& rng, Mesh* mesh, std::vector<Object>* objects);

}  // namespace law::scene
