// Procedural houses: rooms from a binary space partition of a rectangular
// footprint (optionally with a central hallway), doors along a random spanning
// tree of room adjacency plus extra doors that close loops, furniture placed by
// room type, and an optional second floor joined by a straight staircase.
// Deterministic: the same options give byte-identical scenes.
#pragma once

#include <cstdint>

#include "common/core/status.h"
#include "common/scene/scene.h"

namespace law::scene {

struct HouseOptions {
  uint64_t seed = 0;
  int floors = 1;     // 1 or 2
  int min_rooms = 4;  // rooms in the whole house, stairs excluded
  int max_rooms = 12;
  bool furnish = true;
};

// Fixed dimensions (metres), shared with tests.
inline constexpr float kWallThickness = 0.1f;
inline constexpr float kStoreyHeight = 3.0f;  // floor to floor
inline constexpr float kCeilingGap = 0.1f;    // ceiling sits this far below the next floor
inline constexpr float kDoorWidth = 1.0f;
inline constexpr float kDoorHeight = 2.1f;
inline constexpr float kMinRoomSide = 2.6f;
inline constexpr float kStairWidth = 1.6f;
inline constexpr int kStairSteps = 18;  // rise 3.0 / 18 = 0.167 m < max climb 0.2 m
inline constexpr float kStairTread = 0.25f;

core::Result<Scene> GenerateHouse(const HouseOptions& options);

}  // namespace law::scene
