#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>

#include "common/core/fileio.h"
#include "common/core/rng.h"
#include "common/scene/gltf_io.h"
#include "common/scene/house_generator.h"
#include "tests/testing/fixtures.h"

namespace law::scene {
namespace {

namespace fs = std::filesystem;

Scene House(uint64_t seed, int floors = 1) {
  HouseOptions o;
  o.seed = seed;
  o.floors = floors;
  auto r = GenerateHouse(o);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return std::move(r).value();
}

fs::path TempDir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("law_scene_test_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

TEST(HouseGenerator, SameSeedGivesByteIdenticalFiles) {
  for (int floors : {1, 2}) {
    auto a = EncodeGlb(House(5, floors).mesh);
    auto b = EncodeGlb(House(5, floors).mesh);
    auto c = EncodeGlb(House(6, floors).mesh);
    ASSERT_TRUE(a.ok() && b.ok() && c.ok());
    EXPECT_EQ(*a, *b);
    EXPECT_NE(*a, *c);
    EXPECT_EQ(SemanticsToJson(*House(5, floors).semantics), SemanticsToJson(*House(5, floors).semantics));
  }
}

TEST(HouseGenerator, RoomCountsTypesAndCategoriesCoverTheSpec) {
  std::set<RoomType> types;
  std::set<Category> categories;
  for (uint64_t seed = 0; seed < 30; ++seed) {
    Scene s = House(seed, seed % 3 == 0 ? 2 : 1);
    const auto& sem = *s.semantics;
    int rooms = 0;
    for (const auto& r : sem.rooms) {
      if (r.type != RoomType::kStairs) ++rooms;
      types.insert(r.type);
    }
    EXPECT_GE(rooms, 4) << "seed " << seed;
    EXPECT_LE(rooms, 12) << "seed " << seed;
    for (const auto& o : sem.objects) categories.insert(o.category);
    // Every triangle is labelled with a valid room and category.
    ASSERT_EQ(s.mesh.labels.size(), s.mesh.triangles.size());
    for (const auto& l : s.mesh.labels) {
      EXPECT_GE(l.category, 0);
      EXPECT_LT(l.category, kNumCategories);
      EXPECT_LT(l.room, static_cast<int>(sem.rooms.size()));
    }
  }
  EXPECT_GE(types.size(), 9u);  // 8 room types plus stairs at least
  int furniture = 0;
  for (Category c : categories) furniture += static_cast<int>(c) > static_cast<int>(Category::kStairs);
  EXPECT_GE(furniture, 14);
}

// A floor's door graph has a cycle iff it has more doors than rooms minus components.
bool HasLoop(const SceneSemantics& s, int floor) {
  std::vector<int> parent(s.rooms.size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = static_cast<int>(i);
  auto find = [&](int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (const auto& d : s.doors) {
    if (s.rooms[d.rooms[0]].floor != floor) continue;
    int a = find(d.rooms[0]), b = find(d.rooms[1]);
    if (a == b) return true;
    parent[a] = b;
  }
  return false;
}

TEST(HouseGenerator, MostHousesHaveALoopAndEveryRoomHasADoor) {
  int with_loop = 0;
  const int n = 40;
  for (uint64_t seed = 100; seed < 100 + n; ++seed) {
    Scene s = House(seed);
    with_loop += HasLoop(*s.semantics, 0);
    for (const auto& r : s.semantics->rooms) EXPECT_FALSE(r.doors.empty()) << "seed " << seed << " room " << r.id;
  }
  EXPECT_GE(with_loop, n * 3 / 4);
}

TEST(HouseGenerator, TwoFloorsAreJoinedByStairs) {
  Scene s = House(11, 2);
  const auto& sem = *s.semantics;
  EXPECT_EQ(sem.floors, 2);
  int stairs_rooms = 0;
  std::set<int> floors;
  for (const auto& r : sem.rooms) {
    floors.insert(r.floor);
    stairs_rooms += r.type == RoomType::kStairs;
  }
  EXPECT_EQ(floors, (std::set<int>{0, 1}));
  EXPECT_EQ(stairs_rooms, 2);
  int step_tris = 0;
  float top = 0;
  for (size_t t = 0; t < s.mesh.num_triangles(); ++t)
    if (s.mesh.labels[t].category == static_cast<int>(Category::kStairs)) {
      ++step_tris;
      for (auto v : s.mesh.triangles[t]) top = std::max(top, s.mesh.positions[v].y());
    }
  EXPECT_EQ(step_tris, kStairSteps * 12);
  EXPECT_NEAR(top, kStoreyHeight, 1e-4);
}

TEST(HouseGenerator, EveryNameIsAnR2RWord) {
  std::set<std::string> vocab = testing::R2RVocabulary();
  ASSERT_EQ(vocab.size(), 2504u);
  for (int i = 0; i < kNumRoomTypes; ++i) {
    std::istringstream words(RoomTypeName(static_cast<RoomType>(i)));
    for (std::string w; words >> w;) EXPECT_TRUE(vocab.count(w)) << w;
  }
  for (int i = 0; i < kNumCategories; ++i)
    EXPECT_TRUE(vocab.count(CategoryName(static_cast<Category>(i)))) << CategoryName(static_cast<Category>(i));
}

TEST(HouseGenerator, RejectsBadOptions) {
  HouseOptions o;
  o.floors = 3;
  EXPECT_EQ(GenerateHouse(o).status().code(), core::StatusCode::kInvalidArgument);
  o.floors = 1;
  o.min_rooms = 9;
  o.max_rooms = 5;
  EXPECT_EQ(GenerateHouse(o).status().code(), core::StatusCode::kInvalidArgument);
}

// Triangles as sortable records (the writer regroups them by colour).
std::vector<std::tuple<int, int, std::array<uint8_t, 3>, std::array<float, 9>>> Canonical(const Mesh& m) {
  std::vector<std::tuple<int, int, std::array<uint8_t, 3>, std::array<float, 9>>> out;
  for (size_t t = 0; t < m.num_triangles(); ++t) {
    std::array<float, 9> p;
    for (int k = 0; k < 3; ++k)
      for (int c = 0; c < 3; ++c) p[k * 3 + c] = m.positions[m.triangles[t][k]][c];
    out.emplace_back(m.labels[t].room, m.labels[t].category, m.labels[t].color, p);
  }
  std::sort(out.begin(), out.end());
  return out;
}

TEST(GltfIo, RoundTripPreservesGeometryLabelsAndSemantics) {
  Scene s = House(3, 2);
  fs::path dir = TempDir("roundtrip");
  std::string path = (dir / "h.glb").string();
  ASSERT_TRUE(WriteScene(s, path).ok());
  EXPECT_TRUE(fs::exists(SemanticsPathFor(path)));
  auto back = LoadScene(path);
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(Canonical(back->mesh), Canonical(s.mesh));
  ASSERT_TRUE(back->semantics.has_value());
  EXPECT_EQ(SemanticsToJson(*back->semantics), SemanticsToJson(*s.semantics));
  // Written bytes are the encoded bytes.
  auto bytes = core::ReadFile(path);
  EXPECT_EQ(*bytes, *EncodeGlb(s.mesh));
}

TEST(GltfIo, SceneWithoutSidecarOrLabelsLoadsWithDefaults) {
  Mesh m = testing::BoxRoom(0, 0, 2, 2);
  for (auto& l : m.labels) l = TriangleLabel{kNoLabel, kNoLabel, {10, 200, 30}};
  fs::path dir = TempDir("plain");
  Scene s;
  s.mesh = m;
  ASSERT_TRUE(WriteScene(s, (dir / "p.glb").string()).ok());
  auto back = LoadScene((dir / "p.glb").string());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_FALSE(back->semantics.has_value());
  ASSERT_EQ(back->mesh.num_triangles(), m.num_triangles());
  for (const auto& l : back->mesh.labels) {
    EXPECT_EQ(l.room, kNoLabel);
    EXPECT_EQ(l.category, kNoLabel);
    EXPECT_EQ(l.color, (Rgb{10, 200, 30}));  // sRGB -> linear factor -> sRGB is exact
  }
}

TEST(GltfIo, ZUpScenesAreRotatedIntoYUp) {
  Scene s;
  s.mesh.AddQuad({0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {});  // a quad in the z = 0 plane
  s.mesh.positions[2] = {1, 1, 2};                                 // one corner lifted along z
  fs::path dir = TempDir("zup");
  ASSERT_TRUE(WriteScene(s, (dir / "z.glb").string()).ok());
  LoadOptions o;
  o.up_axis = 'z';
  auto back = LoadScene((dir / "z.glb").string(), o);
  ASSERT_TRUE(back.ok());
  float max_y = -1, min_z = 1;
  for (const auto& p : back->mesh.positions) {
    max_y = std::max(max_y, p.y());
    min_z = std::min(min_z, p.z());
  }
  EXPECT_FLOAT_EQ(max_y, 2.0f);   // file z becomes y
  EXPECT_FLOAT_EQ(min_z, -1.0f);  // file y becomes -z
}

TEST(GltfIo, BadFilesGiveOneClearError) {
  fs::path dir = TempDir("bad");
  auto missing = LoadScene((dir / "missing.glb").string());
  EXPECT_EQ(missing.status().code(), core::StatusCode::kNotFound);
  EXPECT_NE(missing.status().message().find("missing.glb"), std::string::npos);

  Scene s = House(2);
  std::string good = *EncodeGlb(s.mesh);
  auto write = [&](const std::string& name, const std::string& bytes) {
    std::string p = (dir / name).string();
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  };
  // Truncated at several points, including inside the header and the JSON chunk.
  for (size_t len : {size_t{0}, size_t{3}, size_t{12}, size_t{40}, good.size() / 2, good.size() - 1}) {
    auto r = LoadScene(write("trunc.glb", good.substr(0, len)));
    EXPECT_FALSE(r.ok()) << "length " << len;
    EXPECT_EQ(r.status().code(), core::StatusCode::kCorruption) << r.status().ToString();
    const std::string& m = r.status().message();
    // (3 bytes are too few for the glb magic: they are read as glTF JSON)
    EXPECT_TRUE(m.find("trunc.glb") != std::string::npos &&
                (m.find("truncated") != std::string::npos || m.find("empty") != std::string::npos ||
                 m.find("not a readable glTF") != std::string::npos))
        << "length " << len << ": " << m;
  }
  // Garbage with a glTF magic and a consistent length.
  std::string junk = good;
  for (size_t i = 20; i < junk.size(); i += 7) junk[i] = static_cast<char>(junk[i] ^ 0x5a);
  auto j = LoadScene(write("junk.glb", junk));
  EXPECT_FALSE(j.ok());
  EXPECT_NE(j.status().message().find("junk.glb"), std::string::npos) << j.status().ToString();
  // Not glTF at all.
  auto t = LoadScene(write("text.glb", "hello world"));
  EXPECT_EQ(t.status().code(), core::StatusCode::kCorruption);
  EXPECT_NE(t.status().message().find("text.glb: not a readable glTF"), std::string::npos) << t.status().ToString();
  // A glTF whose accessor points past its buffer.
  std::string gltf =
      R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":12,"uri":"data:application/octet-stream;base64,AAAAAAAAAAAAAAAA"}],
    "bufferViews":[{"buffer":0,"byteLength":12}],"accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],"nodes":[{"mesh":0}],"scenes":[{"nodes":[0]}]})";
  auto r = LoadScene(write("overrun.gltf", gltf));
  EXPECT_EQ(r.status().code(), core::StatusCode::kCorruption);
  EXPECT_NE(r.status().message().find("needs 36 bytes"), std::string::npos) << r.status().ToString();
}

TEST(GltfIo, MutatedFilesNeverCrash) {
  // Random byte changes (mostly in the header and JSON chunk) and truncations:
  // every load either succeeds or returns an error.
  Scene s = House(2);
  const std::string good = *EncodeGlb(s.mesh);
  const std::string path = (TempDir("mutated") / "m.glb").string();
  core::Rng rng(1);
  int errors = 0;
  for (int i = 0; i < 400; ++i) {
    std::string b = good;
    for (int k = 0, n = 1 + static_cast<int>(rng.UniformInt(0, 8)); k < n; ++k) {
      size_t pos = rng.Bernoulli(0.7) ? static_cast<size_t>(rng.UniformInt(0, 2000))
                                      : static_cast<size_t>(rng.UniformInt(0, b.size() - 1));
      b[pos] = static_cast<char>(rng.UniformInt(0, 255));
    }
    if (rng.Bernoulli(0.2)) b.resize(static_cast<size_t>(rng.UniformInt(0, b.size())));
    std::ofstream(path, std::ios::binary | std::ios::trunc) << b;
    auto r = LoadScene(path, {'y', false});
    if (!r.ok()) {
      ++errors;
      EXPECT_NE(r.status().message().find("m.glb"), std::string::npos) << r.status().ToString();
    }
  }
  EXPECT_GT(errors, 300);  // most mutations are caught, and none crashed
}

// Found by tests/fuzz (scene_fuzz): a label attribute of another component type holding
// a negative or fractional number was cast to uint32 (undefined behaviour), and a node's
// transform could carry finite vertices out of float range (infinite vertices loaded).
TEST(GltfIo, LabelsAndTransformedVerticesOutOfRangeAreErrors) {
  fs::path dir = TempDir("range");
  // One triangle (0,0,0) (1,0,0) (0,1,0), then the floats -1, 2.5, 3, 4, 5 for _ROOM_ID.
  auto gltf = [&](int room_offset, const std::string& node) {
    std::string p = (dir / ("t" + std::to_string(room_offset) + ".gltf")).string();
    std::ofstream(p)
        << R"({"asset":{"version":"2.0"},"buffers":[{"byteLength":56,"uri":"data:application/octet-stream;base64,)"
        << R"(AAAAAAAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAgD8AAAAAAACAvwAAIEAAAEBAAACAQAAAoEA="}],)"
        << R"("bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":20}],)"
        << R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"},)"
        << R"({"bufferView":1,"byteOffset":)" << room_offset << R"(,"componentType":5126,"count":3,"type":"SCALAR"}],)"
        << R"("meshes":[{"primitives":[{"attributes":{"POSITION":0,"_ROOM_ID":1}}]}],)"
        << R"("nodes":[)" << node << R"(],"scenes":[{"nodes":[0]}]})";
    return p;
  };
  auto ok = LoadScene(gltf(8, R"({"mesh":0})"));  // labels 3, 4, 5
  ASSERT_TRUE(ok.ok()) << ok.status().ToString();
  EXPECT_EQ(ok->mesh.labels[0].room, 3);
  for (int offset : {0, 4}) {  // -1, then 2.5
    auto r = LoadScene(gltf(offset, R"({"mesh":0})"));
    EXPECT_EQ(r.status().code(), core::StatusCode::kCorruption) << offset;
    EXPECT_NE(r.status().message().find("_ROOM_ID of vertex 0 is"), std::string::npos) << r.status().ToString();
  }
  auto far = LoadScene(gltf(8, R"({"mesh":0,"scale":[1e300,1,1]})"));
  EXPECT_EQ(far.status().code(), core::StatusCode::kCorruption);
  EXPECT_NE(far.status().message().find("after its node's transform"), std::string::npos) << far.status().ToString();
}

TEST(Semantics, SidecarErrorsNameTheField) {
  Scene s = House(4);
  std::string json = SemanticsToJson(*s.semantics);
  EXPECT_TRUE(SemanticsFromJson(json, "x.json").ok());
  auto bad_version = json;
  bad_version.replace(bad_version.find("\"version\": 1"), 12, "\"version\": 9");
  auto r = SemanticsFromJson(bad_version, "x.json");
  EXPECT_NE(r.status().message().find("unsupported version 9"), std::string::npos) << r.status().ToString();
  auto bad_type = json;
  bad_type.replace(bad_type.find("\"type\": \""), 9, "\"type\": \"garage");
  r = SemanticsFromJson(bad_type, "x.json");
  EXPECT_NE(r.status().message().find("unknown type 'garage"), std::string::npos) << r.status().ToString();
  EXPECT_EQ(SemanticsFromJson("{not json", "x.json").status().code(), core::StatusCode::kCorruption);
  // Unknown extra fields are tolerated.
  auto extra = json;
  extra.insert(1, "\"comment\": \"hand edited\",");
  EXPECT_TRUE(SemanticsFromJson(extra, "x.json").ok());
}

// Found by tests/fuzz (scene_fuzz): the sidecar's integers were read with get<int>(),
// which converts a float (undefined behaviour for -9.2e18) and wraps a wide integer, and
// its floats with get<float>(), which turns 1e300 into infinity; a 'format' or 'version'
// of another type threw out of the reader.
TEST(Semantics, NumbersOfTheWrongTypeOrRangeAreErrors) {
  Scene s = House(4);
  const nlohmann::json good = nlohmann::json::parse(SemanticsToJson(*s.semantics));
  auto with = [&](const char* pointer, const nlohmann::json& value) {
    nlohmann::json j = good;
    j[nlohmann::json::json_pointer(pointer)] = value;
    return SemanticsFromJson(j.dump(), "x.json").status();
  };
  struct Case {
    const char* pointer;
    nlohmann::json value;
    const char* message;
  };
  const Case cases[] = {{"/doors/0/rooms/0", -9.2e18, "door rooms: expected an integer"},
                        {"/doors/0/rooms", nlohmann::json::array({0}), "door rooms: expected a list of 2 integers"},
                        {"/rooms/0/id", uint64_t{1} << 32, "room id: expected an integer"},
                        {"/rooms/0/floor", 1.5, "floor: expected an integer"},
                        {"/rooms/0/floor_y", 1e300, "floor_y: expected a finite number"},
                        {"/rooms/0/polygon/0/1", 1e39, "polygon: expected a finite number"},
                        {"/doors/0/width", "wide", "door width: expected a finite number"},
                        {"/objects/0/heading", -1e300, "heading: expected a finite number"},
                        {"/seed", -1, "seed: expected an unsigned integer"},
                        // j.value() threw type_error (std::terminate) for these:
                        {"/format", 5, "field 'format' is 5"},
                        {"/version", "1", "unsupported version \"1\""},
                        {"/version", 1e300, "unsupported version 1e+300"}};
  for (const auto& c : cases) {
    auto st = with(c.pointer, c.value);
    EXPECT_EQ(st.code(), core::StatusCode::kCorruption) << c.pointer;
    EXPECT_NE(st.message().find(c.message), std::string::npos) << c.pointer << ": " << st.ToString();
  }
}

}  // namespace
}  // namespace law::scene
