#include "tests/testing/fixtures.h"

#include <zlib.h>

#include <nlohmann/json.hpp>
#include <stdexcept>

#include "common/scene/semantics.h"

namespace law::testing {

void AddFloor(scene::Mesh* m, float x0, float z0, float x1, float z1, float y, int room) {
  scene::TriangleLabel l{room, static_cast<int32_t>(scene::Category::kFloor), {120, 120, 120}};
  m->AddQuad({x0, y, z0}, {x0, y, z1}, {x1, y, z1}, {x1, y, z0}, l);
}

scene::Mesh BoxRoom(float x0, float z0, float x1, float z1) {
  scene::Mesh m;
  AddFloor(&m, x0, z0, x1, z1);
  scene::TriangleLabel wall{0, static_cast<int32_t>(scene::Category::kWall), {200, 100, 50}};
  const float t = 0.1f, h = 2.5f;
  m.AddBox({x0 - t, 0, z0 - t}, {x1 + t, h, z0}, wall);  // north (min z)
  m.AddBox({x0 - t, 0, z1}, {x1 + t, h, z1 + t}, wall);  // south
  m.AddBox({x0 - t, 0, z0}, {x0, h, z1}, wall);          // west
  m.AddBox({x1, 0, z0}, {x1 + t, h, z1}, wall);          // east
  scene::TriangleLabel ceil{0, static_cast<int32_t>(scene::Category::kCeiling), {240, 240, 240}};
  m.AddQuad({x0, h, z0}, {x1, h, z0}, {x1, h, z1}, {x0, h, z1}, ceil);
  return m;
}

std::string SharedDataDir() { return LAW_SHARED_DATA_DIR; }
std::string R2RPath(const std::string& rel) { return SharedDataDir() + "/r2r_vlnce_v1-3/" + rel; }
std::string ThirdPartyScenePath(const std::string& file) { return SharedDataDir() + "/thirdparty-scenes/" + file; }

std::string ReadGzip(const std::string& path) {
  gzFile f = gzopen(path.c_str(), "rb");
  if (!f) throw std::runtime_error("cannot open " + path);
  std::string out;
  char buf[1 << 16];
  int n;
  while ((n = gzread(f, buf, sizeof(buf))) > 0) out.append(buf, n);
  gzclose(f);
  return out;
}

std::set<std::string> R2RVocabulary() {
  auto j = nlohmann::json::parse(ReadGzip(R2RPath("val_seen/val_seen.json.gz")));
  std::set<std::string> words;
  for (const auto& w : j.at("instruction_vocab").at("word_list")) words.insert(w.get<std::string>());
  return words;
}

}  // namespace law::testing
