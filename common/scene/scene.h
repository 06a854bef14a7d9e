// A scene: the labelled mesh the renderer and the navmesh are built from, plus
// optional semantics (procedural houses have them; a plain .glb may not).
#pragma once

#include <optional>
#include <string>

#include "common/scene/mesh.h"
#include "common/scene/semantics.h"

namespace law::scene {

struct Scene {
  Mesh mesh;
  std::optional<SceneSemantics> semantics;
};

}  // namespace law::scene
