// R2R-style instructions for a route through a house, from a small grammar with
// varied phrasing: rooms passed, landmarks along the way, turns computed from the
// geometry, stairs when taken, and where to stop. The instruction is split into
// sub-instructions, each mapped to the waypoints it covers (FG-R2R style). Every
// word used is a word of the R2R vocabulary.
#pragma once

#include <string>
#include <vector>

#include "common/core/rng.h"
#include "common/episodes/episode.h"
#include "common/scene/semantics.h"

namespace law::datagen {

struct RouteDescription {
  std::string text;
  std::vector<episodes::SubInstruction> subs;
};

// `rooms[i]` is the room of waypoint i (-1 for a doorway). `start_heading` is the
// agent's heading at the start (radians, habitat convention).
RouteDescription DescribeRoute(const scene::SceneSemantics& sem, const std::vector<geometry::Vec3>& waypoints,
                               const std::vector<int>& rooms, float start_heading, core::Rng& rng);

}  // namespace law::datagen
