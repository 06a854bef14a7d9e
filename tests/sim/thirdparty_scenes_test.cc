// Worlds built from scenes this project did not write: habitat-sim's test assets
// in ../shared/data/thirdparty-scenes (read in place, never copied), and the error
// a flat scene read with the wrong up axis gives.
#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <set>

#include "common/scene/gltf_io.h"
#include "common/sim/world.h"
#include "tests/testing/fixtures.h"

namespace law::sim {
namespace {

namespace fs = std::filesystem;
using geometry::Vec3;
using Rgb = std::array<uint8_t, 3>;

std::shared_ptr<const World> LoadOrDie(const std::string& file, char up_axis) {
  WorldOptions o;
  o.use_navmesh_cache = false;  // the shared data directory is read-only
  o.load.up_axis = up_axis;
  auto w = World::Load(testing::ThirdPartyScenePath(file), o);
  EXPECT_TRUE(w.ok()) << w.status().ToString();
  return std::move(w).value();
}

// What a 128x128 RGB-D view holds: pixels that hit the scene, their distinct
// colours, black ones among them, and the spread of their depth in metres.
struct ViewStats {
  int hits = 0;
  size_t colours = 0;
  int black = 0;
  double depth_sd = 0;
  std::vector<Rgb> hit_rgb;
};

ViewStats RenderStats(const World& world, const geometry::Pose& pose) {
  render::CameraSpec cam;
  cam.width = cam.height = 128;
  std::vector<float> depth(128 * 128);
  std::vector<uint8_t> rgb(128 * 128 * 3);
  EXPECT_TRUE(world.renderer().Render(pose, cam, depth.data(), rgb.data()).ok());
  ViewStats v;
  std::set<Rgb> colours;
  double sum = 0, sum2 = 0;
  for (int i = 0; i < 128 * 128; ++i) {
    if (depth[i] >= 1.0f) continue;  // a miss (or farther than max_depth)
    const Rgb c{rgb[i * 3], rgb[i * 3 + 1], rgb[i * 3 + 2]};
    ++v.hits;
    colours.insert(c);
    v.black += c == Rgb{0, 0, 0};
    v.hit_rgb.push_back(c);
    const double d = depth[i] * cam.max_depth;
    sum += d;
    sum2 += d * d;
  }
  v.colours = colours.size();
  if (v.hits > 0) v.depth_sd = std::sqrt(std::max(0.0, sum2 / v.hits - (sum / v.hits) * (sum / v.hits)));
  return v;
}

// The views are not one flat colour: from 1.25 m above a floor with a 90-degree
// vertical field of view, every row more than 8 px below the horizon sees the
// floor within 10 m (z-depth 1.25 * 64 / v for v px below the centre), 44% of the
// image; the headlight shading (0.35 + 0.65 |cos|) and the bumps' normals give
// many shades of the material colour, and depth spreads over metres.
void ExpectAVariedView(const ViewStats& v, const std::string& what) {
  EXPECT_GT(v.hits, 128 * 128 * 3 / 10) << what;
  EXPECT_GE(v.colours, 32u) << what;
  EXPECT_EQ(v.black, 0) << what;  // every hit has the material's colour, not the miss colour
  EXPECT_GT(v.depth_sd, 0.3) << what;
}

TEST(ThirdPartyScenes, StageFloorRendersShadesOfItsMaterialColour) {
  auto world = LoadOrDie("stage_floor1.glb", 'y');
  std::set<Rgb> materials;
  for (const auto& l : world->scene().mesh.labels) materials.insert(l.color);
  ASSERT_EQ(materials.size(), 1u);  // one material
  const Rgb base = *materials.begin();
  auto centre = world->navmesh().Snap({0, 0, 0});
  ASSERT_TRUE(centre.ok()) << centre.status().ToString();
  for (int k = 0; k < 4; ++k) {
    const std::string what = "heading " + std::to_string(90 * k);
    ViewStats v = RenderStats(*world, {*centre, geometry::QuatFromHeading(geometry::DegToRad(90.0f * k))});
    ExpectAVariedView(v, what);
    // Each pixel is the base colour times one shade factor s (rounded per channel).
    for (const Rgb& c : v.hit_rgb) {
      const double s = c[1] / static_cast<double>(base[1]);  // green is the largest channel
      ASSERT_NEAR(c[0], base[0] * s, 1.0) << what;
      ASSERT_NEAR(c[2], base[2] * s, 1.0) << what;
      ASSERT_GE(s, 0.35 * 0.75 - 0.01) << what;  // darkest: grazing, 10 m away
    }
  }
}

TEST(ThirdPartyScenes, SimpleRoomReadZUpRendersWallsAndFloor) {
  // simple_room.glb is z-up: read with y up its navmesh is one 3 m^2 island; with
  // --up-axis z it is a 10.5 m x 10.8 m floor (no walls) with two boxes on it, and
  // its largest island is 100 m^2. Views from 3.5 m out on each diagonal, looking
  // at the centre.
  auto world = LoadOrDie("simple_room.glb", 'z');
  EXPECT_GT(world->navmesh().IslandArea(0), 90.0f);
  for (auto [x, z] : {std::pair{-3.5f, -3.5f}, std::pair{3.5f, -3.5f}, std::pair{3.5f, 3.5f}, std::pair{-3.5f, 3.5f}}) {
    auto p = world->navmesh().Snap({x, 0, z});
    ASSERT_TRUE(p.ok()) << p.status().ToString();
    const float heading = geometry::HeadingOfDirection(Vec3(0, 0, 0) - *p);
    ExpectAVariedView(RenderStats(*world, {*p, geometry::QuatFromHeading(heading)}),
                      "view from " + std::to_string(x) + ", " + std::to_string(z));
  }
}

TEST(ThirdPartyScenes, PlaneReadYUpIsAFlatSceneErrorThatSuggestsTheUpAxis) {
  // plane.glb lies in x-y (z up). Read with y up it is a vertical 200 m x 200 m
  // sheet, 0 m thick along z: Recast used to say "4000x0 cell grid".
  const std::string path = testing::ThirdPartyScenePath("plane.glb");
  WorldOptions o;
  o.use_navmesh_cache = false;
  auto w = World::Load(path, o);
  ASSERT_FALSE(w.ok());
  const std::string msg = w.status().message();
  EXPECT_EQ(w.status().code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(msg.rfind(path + ": ", 0), 0u) << msg;  // names the file first
  EXPECT_NE(msg.find("flat along z (200.000 x 200.000 x 0.000 m"), std::string::npos) << msg;
  EXPECT_NE(msg.find("read with y up"), std::string::npos) << msg;
  EXPECT_NE(msg.find("--up-axis z"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("cell grid"), std::string::npos) << msg;
}

// The same check the other way round and for a sheet no up axis lays flat, on
// files written here (a 4 m x 4 m quad).
TEST(ThirdPartyScenes, FlatSceneErrorNamesTheAxisWhicheverWayItIsFlat) {
  fs::path dir = fs::temp_directory_path() / "law_flat_scene_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  scene::Scene floor;  // y-up floor: fine with y up, flat along z with --up-axis z
  testing::AddFloor(&floor.mesh, -2, -2, 2, 2);
  const std::string floor_path = (dir / "floor.glb").string();
  ASSERT_TRUE(scene::WriteScene(floor, floor_path).ok());
  WorldOptions o;
  o.use_navmesh_cache = false;
  ASSERT_TRUE(World::Load(floor_path, o).ok());
  o.load.up_axis = 'z';
  auto z = World::Load(floor_path, o);
  ASSERT_FALSE(z.ok());
  EXPECT_NE(z.status().message().find(floor_path + ": the scene is flat along z (4.000 x 4.000 x 0.000 m"),
            std::string::npos)
      << z.status().message();
  EXPECT_NE(z.status().message().find("drop --up-axis z"), std::string::npos) << z.status().message();

  scene::Scene sheet;  // in the y-z plane: a wall with either up axis
  sheet.mesh.AddQuad({0, 0, 0}, {0, 0, 4}, {0, 3, 4}, {0, 3, 0}, {});
  const std::string sheet_path = (dir / "sheet.glb").string();
  ASSERT_TRUE(scene::WriteScene(sheet, sheet_path).ok());
  for (char up : {'y', 'z'}) {
    o.load.up_axis = up;
    auto s = World::Load(sheet_path, o);
    ASSERT_FALSE(s.ok());
    EXPECT_NE(s.status().message().find("flat along x"), std::string::npos) << s.status().message();
    EXPECT_NE(s.status().message().find("no up axis lays"), std::string::npos) << s.status().message();
  }
}

}  // namespace
}  // namespace law::sim
