#include "common/nav/navmesh.h"

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <new>
#include <utility>

#include "common/core/fileio.h"
#include "common/scene/gltf_io.h"
#include "common/scene/house_generator.h"
#include "tests/testing/fixtures.h"

// Counts operator new calls made on the current thread while armed, for the test
// that a path query allocates nothing (plain counters: no dynamic initialisation).
namespace {
thread_local bool g_count_allocations = false;
thread_local long g_allocations = 0;
}  // namespace

// Out of line, so the compiler does not pair an inlined new with free (-Wmismatched-new-delete).
[[gnu::noinline]] void* operator new(std::size_t n) {
  if (g_count_allocations) ++g_allocations;
  if (void* p = std::malloc(n ? n : 1)) return p;
  throw std::bad_alloc();
}
// The nothrow form too (std::stable_sort's buffer): under AddressSanitizer it is not
// forwarded to the one above, and its memory would come to the free() below from ASan's
// operator new (an alloc-dealloc mismatch).
[[gnu::noinline]] void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (g_count_allocations) ++g_allocations;
  return std::malloc(n ? n : 1);
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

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

// What Recast can walk on before erosion, worked out from the triangles alone:
// triangles whose normal points up within the max slope (Recast's test: n.y / |n|
// > cos(slope)). `area` is their horizontal (x-z) projection, the measure a navmesh
// polygon's area has; `perimeter` the horizontal length of the edges of the
// walkable set that no second walkable triangle shares (edges matched by vertex
// positions, as glTF splits vertices); `surface` their area along the slopes.
struct Walkable {
  double area = 0;
  double surface = 0;
  double perimeter = 0;
  int triangles = 0;
};

Walkable WalkableOf(const scene::Mesh& m, float max_slope_deg) {
  Walkable w;
  const double cos_max = std::cos(max_slope_deg * M_PI / 180.0);
  using Key = std::array<float, 3>;
  std::map<std::pair<Key, Key>, int> edges;
  for (const auto& t : m.triangles) {
    const Vec3 &a = m.positions[t[0]], &b = m.positions[t[1]], &c = m.positions[t[2]];
    const Eigen::Vector3d n = (b - a).cast<double>().cross((c - a).cast<double>());
    if (n.norm() == 0 || n.y() / n.norm() <= cos_max) continue;
    ++w.triangles;
    w.area += 0.5 * n.y();  // |n| is twice the area; n.y twice the projected area
    w.surface += 0.5 * n.norm();
    for (int k = 0; k < 3; ++k) {
      const Vec3 &p = m.positions[t[k]], &q = m.positions[t[(k + 1) % 3]];
      Key kp{p.x(), p.y(), p.z()}, kq{q.x(), q.y(), q.z()};
      ++edges[kp < kq ? std::make_pair(kp, kq) : std::make_pair(kq, kp)];
    }
  }
  for (const auto& [e, count] : edges)
    if (count == 1) w.perimeter += std::hypot(e.first[0] - e.second[0], e.first[2] - e.second[2]);
  return w;
}

float NavigableArea(const NavMesh& nav) {
  float total = 0;
  for (int i = 0; i < nav.num_islands(); ++i) total += nav.IslandArea(i);
  return total;
}

scene::Scene LoadOrDie(const std::string& file, char up_axis = 'y') {
  scene::LoadOptions o;
  o.up_axis = up_axis;
  auto s = scene::LoadScene(testing::ThirdPartyScenePath(file), o);
  EXPECT_TRUE(s.ok()) << s.status().ToString();
  return std::move(s).value();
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

// Navigable area by hand on floors that end in a drop (no walls), with habitat's
// settings (cell cs = 0.05 m, agent radius r = 0.1 m). Recast rasterises every
// cell a floor triangle touches; the ledge filter then removes the rim cells
// (their outer neighbour is a drop), and erosion removes ceil(r / cs) = 2 more
// cells: an n-cell side keeps n - 2 * 3 cells, i.e. the floor shrinks by r + cs
// per side. A 10 m x 10 m floor aligned with the grid: n = 200, so
// (194 * 0.05)^2 = 9.7^2 = 94.09 m^2 (the 2x bug reported 188.18).
TEST(NavMesh, IslandAreaOfAnOpenFloorIsItsAreaLessTheErodedBorder) {
  scene::Mesh m;
  testing::AddFloor(&m, -5, -5, 5, 5);
  auto nav = BuildOrDie(m);
  ASSERT_EQ(nav->num_islands(), 1);
  EXPECT_NEAR(nav->IslandArea(0), 9.7f * 9.7f, 0.05f);
  // Two floors, 4 m x 2 m and 1 m x 2 m: (74 * 34 + 14 * 34) cells of 0.0025 m^2.
  scene::Mesh two;
  testing::AddFloor(&two, -5, -1, -1, 1);
  testing::AddFloor(&two, 1, -1, 2, 1);
  auto nav2 = BuildOrDie(two);
  ASSERT_EQ(nav2->num_islands(), 2);
  EXPECT_NEAR(nav2->IslandArea(0), 74 * 34 * 0.0025f, 0.02f);
  EXPECT_NEAR(nav2->IslandArea(1), 14 * 34 * 0.0025f, 0.02f);
}

// The navmesh's area on scenes this project did not write (habitat-sim's test
// assets, ../shared/data/thirdparty-scenes), against what the triangles give.
//
// General bound, for any walkable set of (horizontal) area A and boundary length P
// (WalkableOf): the navigable region lies at least r inside the walkable boundary
// (2 eroded cells plus the ledge cell, measured from a rasterised boundary at most
// one cell outside the true one) and at most r + 2 cs inside it (r + cs as built,
// plus one cell for where the boundary falls in its cell and contour
// simplification). Shrinking a rectangle's outline inwards by d leaves
// A - P d + 4 d^2, so  A - P (r + 2 cs) < navigable < A - P r + 4 r^2.
void ExpectAreaWithinTheErodedBounds(const Walkable& w, float navigable) {
  const double r = 0.1, cs = 0.05;
  EXPECT_LT(navigable, w.area - w.perimeter * r + 4 * r * r);
  EXPECT_GT(navigable, w.area - w.perimeter * (r + 2 * cs));
}

TEST(ThirdPartyScenes, StageFloorNavigableAreaIsTheWalkableAreaLessTheAgentBorder) {
  // stage_floor1.glb: a 20 m floor with bumps, bounds +-9.9988 m in x and z. All
  // 2048 triangles are walkable (up-facing, under 45 degrees) and cover the square
  // of side W = 19.9976 m: A = W^2 = 399.91 m^2 horizontally (403.5 m^2 along the
  // bumps), P = 4 W = 79.99 m.
  scene::Scene s = LoadOrDie("stage_floor1.glb");
  const Walkable w = WalkableOf(s.mesh, NavMeshSettings{}.agent_max_slope);
  EXPECT_EQ(w.triangles, 2048);
  EXPECT_NEAR(w.area, 19.9976 * 19.9976, 0.01);
  EXPECT_NEAR(w.surface, 403.5, 0.05);  // the figure in the scenes' README
  EXPECT_NEAR(w.perimeter, 4 * 19.9976, 0.01);
  auto nav = BuildOrDie(s.mesh);
  ASSERT_EQ(nav->num_islands(), 1);
  // Exactly, as for the 10 m floor above: the grid starts at the min corner and a
  // side touches ceil(W / cs) = 400 cells; 400 - 6 = 394 cells = 19.70 m, so
  // 388.09 m^2 (the 2x bug reported 776.18).
  EXPECT_NEAR(nav->IslandArea(0), 19.7f * 19.7f, 0.1f);
  ExpectAreaWithinTheErodedBounds(w, NavigableArea(*nav));
}

TEST(ThirdPartyScenes, PlaneNavigableAreaIsTheWalkableAreaLessTheAgentBorder) {
  // plane.glb: a 200 m x 200 m plane in x-y, z-up, 2048 triangles. A = 40,000 m^2,
  // P = 800 m. Grid: 4000 cells per side, 3994 kept: 199.7^2 = 39,880.09 m^2 (the
  // 2x bug reported 79,760.19).
  scene::Scene s = LoadOrDie("plane.glb", 'z');
  const Walkable w = WalkableOf(s.mesh, NavMeshSettings{}.agent_max_slope);
  EXPECT_EQ(w.triangles, 2048);
  EXPECT_NEAR(w.area, 40000.0, 0.01);
  EXPECT_NEAR(w.perimeter, 800.0, 0.001);
  auto nav = BuildOrDie(s.mesh);
  ASSERT_EQ(nav->num_islands(), 1);
  EXPECT_NEAR(nav->IslandArea(0), 199.7f * 199.7f, 1.0f);  // one row of cells is 10 m^2
  ExpectAreaWithinTheErodedBounds(w, NavigableArea(*nav));
}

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

// The oracle's hot path: a geodesic query reuses the path buffers of the pooled
// Detour query object (before: a 4096-entry polygon buffer, a 4096-corner buffer
// and the corner vector, three allocations per call); ShortestPath allocates only
// the vector it returns.
TEST(NavMesh, PathQueriesAllocateNothingButTheirResult) {
  scene::Scene s = House(21);
  auto nav = BuildOrDie(s.mesh);
  core::Rng rng(6);
  std::vector<std::pair<Vec3, Vec3>> pairs;
  for (int i = 0; i < 50; ++i) pairs.emplace_back(nav->RandomNavigablePoint(rng), nav->RandomNavigablePoint(rng));
  ASSERT_TRUE(std::isfinite(nav->GeodesicDistance(pairs[0].first, pairs[0].second)));  // the pool's first object
  float total = 0;
  g_allocations = 0;
  g_count_allocations = true;
  for (const auto& [a, b] : pairs) total += nav->GeodesicDistance(a, b);
  total += nav->GeodesicDistance(pairs[0].first, Vec3(30, 0, 30));  // off the navmesh: no message built either
  g_count_allocations = false;
  EXPECT_EQ(g_allocations, 0);
  EXPECT_TRUE(std::isinf(total));
  g_allocations = 0;
  g_count_allocations = true;
  size_t corners = 0;
  for (const auto& [a, b] : pairs) {
    auto path = nav->ShortestPath(a, b);
    corners += path.ok() ? path->size() : 0;
  }
  g_count_allocations = false;
  EXPECT_EQ(g_allocations, static_cast<long>(pairs.size()));
  EXPECT_GE(corners, 2 * pairs.size());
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
    ASSERT_TRUE(nav->IsNavigable(p)) << "step " << i << " left the navmesh at (" << p.x() << ", " << p.y() << ", "
                                     << p.z() << ")";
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
  EXPECT_GE(slide->position.z(), -1.9f - 0.03f);      // held at the eroded edge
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
