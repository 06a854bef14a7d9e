// Procedural R2R-like episodes and whole datasets in the VLN-CE layout.
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "common/datagen/nav_graph.h"
#include "common/episodes/episode.h"
#include "common/sim/world.h"

namespace law::datagen {

struct GeneratorOptions {
  float min_geodesic = 5.0f;  // start-goal geodesic distance range (m)
  float max_geodesic = 20.0f;
  int min_waypoints = 4;  // reference_path nodes
  int max_waypoints = 8;
  // Share of episodes whose route deliberately takes a longer way (through a
  // room or past an object off the shortest route); each such route has
  // nDTW(shortest path, step path) < detour_max_ndtw.
  float detour_share = 0.35f;
  float detour_max_ndtw = 0.8f;
  // A route that is not a detour is kept only if nDTW(shortest path, step path)
  // >= this (0: any): the nav-graph's room-to-door-to-room routes can wander
  // from the navmesh's shortest path, where R2R's references rarely do.
  float shortest_min_ndtw = 0.0f;
  // Each reference waypoint is at least this much nearer the goal (geodesic)
  // than the previous one; -infinity turns the rule off.
  float min_progress = 0.5f;
  // Keep only episodes that the LAW pano and step oracles follow to the goal
  // (nDTW to the gt path >= validate_min_ndtw): the dataset is consistent with
  // the supervision it is meant to test. When off, every episode is still
  // tried with both oracles and the ones they stray on are counted.
  bool validate_law = true;
  float validate_min_ndtw = 0.85f;
  float goal_radius = 3.0f;  // goals[].radius as VLN-CE R2R writes it
  int token_length = 200;    // instruction_tokens padding
};

struct GeneratedEpisode {
  episodes::Episode episode;
  episodes::GroundTruth gt;
  float ndtw_shortest = 1.0f;  // nDTW(shortest path, step path)
  bool detour = false;
  // The LAW oracle as agent misses the goal (success distance) or the reference (nDTW < validate_min_ndtw).
  bool pano_strays = false, step_strays = false;
};

// How a preset of `law dataset gen` sets the generator. "benchmark" (the
// default): routes the LAW oracles follow cleanly, 35% built to take a described
// longer way. "r2r-like": like R2R, 6% of the routes take a described longer way
// and every other one stays near the shortest path (nDTW(shortest, reference)
// >= 0.8), so the share below 0.8 is R2R's ~6%; no waypoint-progress rule and
// no oracle filter (strays counted instead). InvalidArgument for another name.
core::Status ApplyPreset(const std::string& name, GeneratorOptions* options);

// Runs the shortest-path follower from `start` through `targets` in order
// (switching when within 0.5 m of one), recording the positions after each
// forward step (start first) and every action, STOP last. Unavailable if a
// target is unreachable or the step limit is hit.
core::Result<episodes::GroundTruth> FollowRoute(std::shared_ptr<const sim::World> world, const geometry::Pose& start,
                                                const std::vector<geometry::Vec3>& targets, int max_steps = 500);

// How far an episode's described route is from the shortest one: nDTW of the
// follower's path from the episode's start pose to its goal against the dense
// reference `gt.locations` (1 = the same path). Unavailable when the follower
// does not reach the goal (FollowRoute's error).
core::Result<double> ShortestPathNdtw(std::shared_ptr<const sim::World> world, const episodes::Episode& ep,
                                      const episodes::GroundTruth& gt);

// `count` episodes in one house. Ids start at `first_id`; unknown-word count added to *unknown.
core::Result<std::vector<GeneratedEpisode>> GenerateEpisodes(std::shared_ptr<const sim::World> world,
                                                             const std::string& scene_id, const NavGraph& graph,
                                                             const episodes::Vocabulary& vocab,
                                                             const GeneratorOptions& options, int count, uint64_t seed,
                                                             int64_t first_id, int* unknown = nullptr);

// The splits a generated dataset can hold, in the order GenerateDataset makes them.
inline constexpr int kNumSplits = 4;
inline constexpr const char* kSplitNames[kNumSplits] = {"train", "val_seen", "val_unseen", "test"};

// House k of a dataset of seed s is generated from seed s * kHousesPerSeed + k
// (scene "house_<that>"), k < kHousesPerSeed, so two datasets of different seeds
// share no house. A test split's houses come from seeds at kTestHouseSeeds and
// above (scene "test_house_<seed - kTestHouseSeeds>"), which no other split's
// formula reaches: disjoint by construction from every train, val_seen,
// val_unseen (and dev) house any `law dataset gen` makes.
inline constexpr uint64_t kHousesPerSeed = 1000;
inline constexpr uint64_t kTestHouseSeeds = uint64_t{1} << 63;
inline constexpr uint64_t kMaxDatasetSeed = (kTestHouseSeeds - 1) / kHousesPerSeed - 1;

struct DatasetOptions {
  std::string out_dir;
  int houses = 10;  // train houses (train and val_seen)
  int val_unseen_houses = 3;
  int episodes_per_house = 50;  // train
  int val_episodes_per_house = 10;
  uint64_t seed = 0;
  // A test split of its own houses, generated as val_unseen is (the same
  // generator settings, two-floor rule and episodes per house unless given):
  // house k from seed kTestHouseSeeds + test_seed * kHousesPerSeed + k, k = 0, 1, ...
  // until test_houses of them hold their episodes (a house too small for its
  // routes is skipped and named in DatasetSummary::test_skipped).
  int test_houses = 0;
  int test_episodes_per_house = -1;  // -1: val_episodes_per_house
  uint64_t test_seed = 0;
  // Only the test split (into a dataset whose other splits exist already, or not).
  bool test_only = false;
  std::string vocab_path;   // a VLN-CE split file whose instruction_vocab is used
  int two_floor_every = 4;  // every k-th house gets a second floor (0: never)
  GeneratorOptions generator;
};

struct DatasetSummary {
  int episodes[kNumSplits] = {0, 0, 0, 0};  // train, val_seen, val_unseen, test
  int detours = 0;
  int below_08 = 0;                         // episodes with nDTW(shortest, step) < 0.8
  int test_detours = 0, test_below_08 = 0;  // of them, in the test split
  std::vector<int> test_skipped;            // test houses (k) too small for their episodes, taken over by the next
  int pano_strays = 0, step_strays = 0;     // episodes the LAW oracles stray on (counted when not filtered)
  int unknown_tokens = 0;
};

// Writes OUT/scenes/procedural/house_K/house_K.glb (+ sidecar, navmesh) and
// OUT/{train,val_seen,val_unseen}/{split}.json.gz and {split}_gt.json.gz; with
// test houses also OUT/scenes/procedural/test_house_K/ and OUT/test/. The test
// split changes nothing in the others (they are the same bytes with it or
// without it, and test_only writes only it).
core::Result<DatasetSummary> GenerateDataset(const DatasetOptions& options,
                                             const std::function<void(int done, int total)>& progress = {});

}  // namespace law::datagen
