#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "common/core/fileio.h"
#include "common/nav/navmesh.h"
#include "common/scene/house_generator.h"
#include "tests/testing/fixtures.h"

namespace law::nav {
namespace {

namespace fs = std::filesystem;
using geometry::Vec3;

scene::Scene House(uint64_t seed, int floors = 1) {
  scene::HouseOptions o;
  o.seed = seed;
  o.floors = floors;
  return std::move(scene::GenerateHouse(o)).value();
}

std::unique_ptr<NavMesh> BuildOrDie(const scene::Mesh& m) {
  auto r = NavMesh::Build(m);
  EXPECT_TRUE(r.ok()) << r.status().ToString();
  return std::move(r).value();
}

// For each room, some navigable points of the largest island inside it.
std::vector<std::vector<Vec3>> PointsPerRoom(const NavMesh& nav, const scene::SceneSemantics& sem, int samples) {
  std::vector<std::vector<Vec3>> per_room(sem.rooms.size());
  core::Rng rng(9);
  for (int i = 0; i < samples; ++i) {
    Vec3 p = nav.RandomNavigablePoint(rng);
    int room = sem.RoomAt(p);
    if (room >= 0 && per_room[room].size() < 3) per_room[room].push_back(p);
  }
  return per_room;
}

class HouseNav : public ::testing::TestWithParam<std::pair<uint64_t, int>> {};

TEST_P(HouseNav, EveryRoomReachableFromEveryOtherAndEveryDoorNavigable) {
  auto [seed, floors] = GetParam();
  scene::Scene s = House(seed, floors);
  auto nav = BuildOrDie(s.mesh);
  const auto& sem = *s.semantics;
  auto per_room = PointsPerRoom(*nav, sem, 6000);
  for (size_t r = 0; r < sem.rooms.size(); ++r) {
    ASSERT_FALSE(per_room[r].empty()) << "seed " << seed << ": no navigable point of the main island in room " << r
                                      << " (" << sem.rooms[r].name << ")";
  }
  for (size_t a = 0; a < sem.rooms.size(); ++a)
    for (size_t b = a + 1; b < sem.rooms.size(); ++b) {
      float d = nav->GeodesicDistance(per_room[a][0], per_room[b][0]);
      EXPECT_TRUE(std::isfinite(d)) << "seed " << seed << ": room " << a << " -> room " << b;
      EXPECT_GE(d + 1e-3f, (per_room[a][0] - per_room[b][0]).norm());
    }
  for (const auto& door : sem.doors) {
    EXPECT_TRUE(nav->IsNavigable(door.position, 0.5f))
        << "seed " << seed << ": door " << door.id << " at (" << door.position.x() << ", " << door.position.z() << ")";
    EXPECT_EQ(nav->IslandId(door.position), 0) << "seed " << seed << " door " << door.id;
  }
}

INSTANTIATE_TEST_SUITE_P(Seeds, HouseNav,
                         ::testing::Values(std::make_pair(0ull, 1), std::make_pair(1ull, 1), std::make_pair(2ull, 1),
                                           std::make_pair(3ull, 1), std::make_pair(4ull, 1), std::make_pair(5ull, 1),
                                           std::make_pair(6ull, 2), std::make_pair(7ull, 2), std::make_pair(8ull, 2)));

TEST(NavMesh, GeodesicAtLeastEuclideanOnSampledPairs) {
  scene::Scene s = House(21);
  auto nav = BuildOrDie(s.mesh);
  core::Rng rng(1);
  int finite = 0;
  for (int i = 0; i < 300; ++i) {
    Vec3 a = nav->RandomNavigablePoint(rng), b = nav->RandomNavigablePoint(rng);
    float g = nav->GeodesicDistance(a, b);
    ASSERT_TRUE(std::isfinite(g));
    ++finite;
    EXPECT_GE(g + 1e-4f, (a - b).norm());
  }
  EXPECT_EQ(finite, 300);
}

TEST(NavMesh, GeodesicEqualsEuclideanOnAnOpenFloor) {
  scene::Mesh m;
  testing::AddFloor(&m, -5, -5, 5, 5);
  auto nav = BuildOrDie(m);
  core::Rng rng(2);
  for (int i = 0; i < 100; ++i) {
    Vec3 a = nav->RandomNavigablePoint(rng), b = nav->RandomNavigablePoint(rng);
    EXPECT_NEAR(nav->GeodesicDistance(a, b), (a - b).norm(), 1e-3);
  }
  auto path = nav->ShortestPath({-3, 0, 0}, {3, 0, 1});
  ASSERT_TRUE(path.ok());
  EXPECT_EQ(path->size(), 2u);  // straight line: start and end only
}

TEST(NavMesh, GeodesicGoesAroundAWall) {
  // A 6 x 4 room split by a wall from z = -2 to z = 1 at x = 0: from (-1, 0) to (1, 0)
  // the path must pass the wall's free end (clearance 0.1 m radius).
  scene::Mesh m = testing::BoxRoom(-3, -2, 3, 2);
  m.AddBox({-0.05f, 0, -2}, {0.05f, 2.5f, 1.0f}, {});
  auto nav = BuildOrDie(m);
  float d = nav->GeodesicDistance({-1, 0, 0}, {1, 0, 0});
  // Via the eroded corners (-0.15, 1.1) and (0.15, 1.1): 2 * sqrt(0.85^2 + 1.1^2) + 0.3 = 3.08;
  // the straight line would be 2.0.
  EXPECT_GT(d, 2.95f);
  EXPECT_LT(d, 3.35f);
}

TEST(NavMesh, UnreachableGoalIsInfinity) {
  scene::Mesh m;
  testing::AddFloor(&m, -5, -1, -1, 1);
  testing::AddFloor(&m, 1, -1, 5, 1);
  auto nav = BuildOrDie(m);
  EXPECT_EQ(nav->num_islands(), 2);
  EXPECT_NE(nav->IslandId({-3, 0, 0}), nav->IslandId({3, 0, 0}));
  EXPECT_TRUE(std::isinf(nav->GeodesicDistance({-3, 0, 0}, {3, 0, 0})));
  auto path = nav->ShortestPath({-3, 0, 0}, {3, 0, 0});
  EXPECT_EQ(path.status().code(), core::StatusCode::kUnavailable);
  EXPECT_NE(path.status().message().find("unreachable"), std::string::npos);
}

TEST(NavMesh, RandomPointsLieOnTheLargestIsland) {
  scene::Mesh m;
  testing::AddFloor(&m, -5, -1, -1, 1);  // 8 m^2
  testing::AddFloor(&m, 1, -1, 2, 1);    // 2 m^2
  auto nav = BuildOrDie(m);
  EXPECT_GT(nav->IslandArea(0), nav->IslandArea(1));
  core::Rng rng(3);
  for (int i = 0; i < 200; ++i) {
    Vec3 p = nav->RandomNavigablePoint(rng);
    EXPECT_EQ(nav->IslandId(p), 0);
    EXPECT_LT(p.x(), -0.9f);
    EXPECT_TRUE(nav->IsNavigable(p));
  }
}

TEST(NavMesh, SlidingStepNeverLeavesTheNavmesh) {
  scene::Scene s = House(5);
  auto nav = BuildOrDie(s.mesh);
  core::Rng rng(4);
  Vec3 p = nav->RandomNavigablePoint(rng);
  float heading = 0;
  int collisions = 0;
  for (int i = 0; i < 3000; ++i) {
    if (rng.Bernoulli(0.3)) heading += static_cast<float>(rng.UniformInt(-3, 3)) * geometry::DegToRad(15);
    Vec3 to = p + Vec3(-std::sin(heading), 0, -std::cos(heading)) * 0.25f;
    auto r = nav->TryStep(p, to);
    ASSERT_TRUE(r.ok()) << r.status().ToString();
    collisions += r->collided;
    Vec3 moved = r->position - p;
    EXPECT_LE(std::hypot(moved.x(), moved.z()), 0.25f + 1e-3f);  // horizontal: floors are not flat to the mm
    p = r->position;
    ASSERT_TRUE(nav->IsNavigable(p)) << "step " << i << " left the navmesh at (" << p.x() << ", " << p.y() << ", " << p.z() << ")";
  }
  EXPECT_GT(collisions, 0);  // a long random walk in a house hits walls
}

TEST(NavMesh, StepIntoAWallSlidesAndReportsCollision) {
  scene::Mesh m = testing::BoxRoom(-2, -2, 2, 2);
  auto nav = BuildOrDie(m);
  // Free step: exactly 0.25 m, no collision.
  auto free = nav->TryStep({0, 0, 0}, {0, 0, -0.25f});
  ASSERT_TRUE(free.ok());
  EXPECT_FALSE(free->collided);
  EXPECT_NEAR(free->position.z(), -0.25f, 1e-3);
  // Diagonal step into the north wall (inner face z = -2, radius 0.1): slides along x.
  auto start = nav->Snap({0, 0, -1.85f});
  ASSERT_TRUE(start.ok());
  auto slide = nav->TryStep(*start, *start + Vec3(0.15f, 0, -0.2f));
  ASSERT_TRUE(slide.ok());
  EXPECT_TRUE(slide->collided);
  EXPECT_GE(slide->position.z(), -1.9f - 0.03f);  // held at the eroded edge
  EXPECT_GT(slide->position.x(), start->x() + 0.1f);  // kept its sideways motion
}

TEST(NavMesh, CacheIsReusedAndRebuiltWhenSceneOrSettingsChange) {
  scene::Scene s = House(8);
  fs::path dir = fs::temp_directory_path() / "law_nav_cache_test";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::string cache = (dir / "h.navmesh").string();
  bool rebuilt = false;
  auto a = NavMesh::LoadOrBuild(s.mesh, 111, cache, {}, &rebuilt);
  ASSERT_TRUE(a.ok());
  EXPECT_TRUE(rebuilt);
  auto b = NavMesh::LoadOrBuild(s.mesh, 111, cache, {}, &rebuilt);
  ASSERT_TRUE(b.ok());
  EXPECT_FALSE(rebuilt);
  EXPECT_EQ((*a)->num_polygons(), (*b)->num_polygons());
  EXPECT_EQ((*a)->Serialize(111), (*b)->Serialize(111));
  // Other scene bytes.
  ASSERT_TRUE(NavMesh::LoadOrBuild(s.mesh, 222, cache, {}, &rebuilt).ok());
  EXPECT_TRUE(rebuilt);
  // Other settings.
  NavMeshSettings wide;
  wide.agent_radius = 0.2f;
  ASSERT_TRUE(NavMesh::LoadOrBuild(s.mesh, 222, cache, wide, &rebuilt).ok());
  EXPECT_TRUE(rebuilt);
  ASSERT_TRUE(NavMesh::LoadOrBuild(s.mesh, 222, cache, wide, &rebuilt).ok());
  EXPECT_FALSE(rebuilt);
  // A corrupted cache is rebuilt, not trusted.
  auto bytes = *core::ReadFile(cache);
  bytes[bytes.size() / 2] ^= 0x1;
  std::ofstream(cache, std::ios::binary) << bytes;
  auto direct = NavMesh::Deserialize(bytes, 222, wide, cache);
  EXPECT_EQ(direct.status().code(), core::StatusCode::kCorruption);
  EXPECT_NE(direct.status().message().find("CRC"), std::string::npos);
  ASSERT_TRUE(NavMesh::LoadOrBuild(s.mesh, 222, cache, wide, &rebuilt).ok());
  EXPECT_TRUE(rebuilt);
  EXPECT_FALSE(NavMesh::Deserialize(bytes.substr(0, 10), 222, wide, cache).ok());
}

TEST(NavMesh, SceneWithNoNavigableFloorIsAnError) {
  scene::Mesh walls;
  walls.AddBox({0, 0, 0}, {0.1f, 2.5f, 4}, {});
  walls.AddBox({2, 0, 0}, {2.1f, 2.5f, 4}, {});
  auto r = NavMesh::Build(walls);
  EXPECT_EQ(r.status().code(), core::StatusCode::kUnavailable);
  EXPECT_NE(r.status().message().find("no navigable floor"), std::string::npos);
  EXPECT_EQ(NavMesh::Build(scene::Mesh{}).status().code(), core::StatusCode::kUnavailable);
}

TEST(NavMesh, PointsOffTheNavmeshAndNaNAreRejected) {
  scene::Mesh m;
  testing::AddFloor(&m, -1, -1, 1, 1);
  auto nav = BuildOrDie(m);
  EXPECT_TRUE(nav->IsNavigable({0, 0, 0}));
  EXPECT_FALSE(nav->IsNavigable({5, 0, 0}));
  EXPECT_FALSE(nav->IsNavigable({0, 3, 0}));
  auto off = nav->Snap({20, 0, 20});
  EXPECT_EQ(off.status().code(), core::StatusCode::kNotFound);
  EXPECT_NE(off.status().message().find("20.000"), std::string::npos);
  const float nan = std::nanf("");
  EXPECT_EQ(nav->Snap({nan, 0, 0}).status().code(), core::StatusCode::kInvalidArgument);
  EXPECT_FALSE(nav->IsNavigable({nan, 0, 0}));
  EXPECT_TRUE(std::isinf(nav->GeodesicDistance({nan, 0, 0}, {0, 0, 0})));
  EXPECT_EQ(nav->TryStep({0, 0, 0}, {nan, 0, 0}).status().code(), core::StatusCode::kInvalidArgument);
  EXPECT_EQ(nav->IslandId({nan, 0, 0}), -1);
  EXPECT_TRUE(std::isinf(nav->GeodesicDistance({0, 0, 0}, {30, 0, 30})));
}

}  // namespace
}  // namespace law::nav
