// The scene loader (common/scene: LoadScene, tinygltf under it, and the
// NAME.semantics.json sidecar) on arbitrary bytes. The input is the .glb (or .gltf
// JSON) file, optionally followed by kSidecarMark and the sidecar's text; both are
// written as house.glb and house.semantics.json in a scratch directory, since the
// loader finds the sidecar beside the scene; either part may start with a "#N K" line
// (json_substitute.h: a .gltf or the sidecar with one value of another type). A scene
// that loads must have finite vertices, indices inside them, a label per triangle, and
// semantics with finite numbers and rooms that exist.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "common/scene/gltf_io.h"
#include "tests/fuzz/fuzz_input.h"
#include "tests/fuzz/json_substitute.h"

namespace {

constexpr std::string_view kSidecarMark = "\n--law-semantics--\n";

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "scene_fuzz: %s\n", what);
  std::abort();
}

void CheckSemantics(const law::scene::SceneSemantics& s) {
  bool finite = true;
  for (const auto& r : s.rooms) {
    finite = finite && std::isfinite(r.floor_y);
    for (const auto& p : r.polygon) finite = finite && p.allFinite();
  }
  for (const auto& d : s.doors) {
    finite = finite && d.position.allFinite() && std::isfinite(d.width);
    for (int r : d.rooms)
      if (r < 0 || r >= static_cast<int>(s.rooms.size())) Fail("a loaded door names a room that does not exist");
  }
  for (const auto& o : s.objects)
    finite = finite && o.position.allFinite() && o.bbox.min.allFinite() && o.bbox.max.allFinite() &&
             std::isfinite(o.heading);
  if (!finite) Fail("loaded semantics hold a number that is not finite");
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  law::fuzz::QuietLogs();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const std::string glb = law::fuzz::ScratchDir() + "/house.glb";
  static const std::string sidecar = law::scene::SemanticsPathFor(glb);
  const std::string_view in = law::fuzz::AsView(data, size);
  const size_t mark = in.find(kSidecarMark);
  law::fuzz::WriteFileOrDie(glb, law::fuzz::SubstituteJsonValue(in.substr(0, mark)));
  if (mark == std::string_view::npos) {
    std::error_code ec;
    std::filesystem::remove(sidecar, ec);
  } else {
    law::fuzz::WriteFileOrDie(sidecar, law::fuzz::SubstituteJsonValue(in.substr(mark + kSidecarMark.size())));
  }
  for (char up : {'y', 'z'}) {
    auto scene = law::scene::LoadScene(glb, {.up_axis = up});
    if (!scene.ok()) return 0;
    const auto& mesh = scene->mesh;
    if (mesh.labels.size() != mesh.triangles.size()) Fail("a loaded scene has triangles without labels");
    for (const auto& t : mesh.triangles)
      for (uint32_t v : t)
        if (v >= mesh.positions.size()) Fail("a loaded scene has an index past its vertices");
    for (const auto& p : mesh.positions)
      if (!p.allFinite()) Fail("a loaded scene has a vertex that is not finite");
    if (scene->semantics) CheckSemantics(*scene->semantics);
  }
  return 0;
}
