// glTF IO. A scene is written as binary glTF (`NAME.glb`, one primitive per
// colour, with per-vertex `_ROOM_ID` and `_CATEGORY_ID` attributes) plus a JSON
// sidecar (`NAME.semantics.json`). Any `.glb`/`.gltf` loads; semantics are
// optional, and a scene without them has labels -1 and material colours.
#pragma once

#include <string>

#include "common/core/status.h"
#include "common/scene/scene.h"

namespace law::scene {

struct LoadOptions {
  // Matterport3D/HM3D exports are z-up: 'z' rotates them into habitat's y-up frame.
  char up_axis = 'y';
  bool read_semantics = true;  // read NAME.semantics.json next to NAME.glb if present
};

// "dir/house.glb" -> "dir/house.semantics.json".
std::string SemanticsPathFor(const std::string& glb_path);

// Writes `scene` to `glb_path` (atomically) and, if it has semantics, the sidecar.
core::Status WriteScene(const Scene& scene, const std::string& glb_path);
// The .glb bytes WriteScene would write (for hashing and tests).
core::Result<std::string> EncodeGlb(const Mesh& mesh);

core::Result<Scene> LoadScene(const std::string& path, const LoadOptions& options = {});

}  // namespace law::scene
