// The procedural dataset end to end: generation constraints, determinism, and
// the oracles scored with the metrics (LAW follows the reference; the goal
// oracle cuts detours short).
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>

#include "common/core/fileio.h"
#include "common/datagen/generator.h"
#include "common/eval/evaluator.h"
#include "common/metrics/metrics.h"
#include "common/oracle/oracle.h"
#include "common/scene/house_generator.h"
#include "tests/testing/fixtures.h"

namespace law::datagen {

using namespace episodes;  // NOLINT: the generator writes episodes
namespace {

namespace fs = std::filesystem;

DatasetOptions Options(const std::string& dir) {
  DatasetOptions o;
  o.out_dir = dir;
  o.houses = 3;
  o.val_unseen_houses = 1;
  o.episodes_per_house = 12;
  o.val_episodes_per_house = 4;
  o.seed = 5;
  o.two_floor_every = 2;
  o.vocab_path = testing::R2RPath("val_seen/val_seen.json.gz");
  return o;
}

class GeneratedDataset : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    // ctest runs each test case in its own process, in parallel: one directory per process.
    dir_ = new std::string((fs::temp_directory_path() / ("law_gen_test_" + std::to_string(::getpid()))).string());
    fs::remove_all(*dir_);
    auto s = GenerateDataset(Options(*dir_));
    ASSERT_TRUE(s.ok()) << s.status().ToString();
    summary_ = new DatasetSummary(*s);
  }
  static void TearDownTestSuite() { fs::remove_all(*dir_); }
  static std::string* dir_;
  static DatasetSummary* summary_;
};
std::string* GeneratedDataset::dir_ = nullptr;
DatasetSummary* GeneratedDataset::summary_ = nullptr;

TEST_F(GeneratedDataset, SplitsAndScenesFollowTheVlnCeLayout) {
  EXPECT_EQ(summary_->episodes[0], 36);
  EXPECT_EQ(summary_->episodes[1], 12);
  EXPECT_EQ(summary_->episodes[2], 4);
  std::set<std::string> scenes[3];
  std::set<std::string> ids;
  const char* splits[] = {"train", "val_seen", "val_unseen"};
  for (int s = 0; s < 3; ++s) {
    auto d = LoadDataset(SplitPath(*dir_, splits[s]));
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    EXPECT_EQ(d->vocab.size(), 2504);
    for (const auto& e : d->episodes) {
      scenes[s].insert(e.scene_id);
      EXPECT_TRUE(ids.insert(e.episode_id).second) << "duplicate id " << e.episode_id;
      EXPECT_TRUE(fs::exists(fs::path(*dir_) / "scenes" / e.scene_id)) << e.scene_id;
    }
  }
  for (const auto& s : scenes[1]) EXPECT_TRUE(scenes[0].count(s)) << "val_seen scene not in train: " << s;
  for (const auto& s : scenes[2]) EXPECT_FALSE(scenes[0].count(s)) << "val_unseen scene in train: " << s;
}

TEST_F(GeneratedDataset, EpisodesMeetTheR2RConstraints) {
  auto d = *LoadDataset(SplitPath(*dir_, "train"));
  auto gt = *LoadGroundTruth(GroundTruthPath(*dir_, "train"));
  for (const auto& e : d.episodes) {
    SCOPED_TRACE("episode " + e.episode_id);
    EXPECT_GE(e.geodesic_distance, 5.0f);
    EXPECT_LE(e.geodesic_distance, 20.0f);
    EXPECT_GE(e.reference_path.size(), 4u);
    EXPECT_LE(e.reference_path.size(), 8u);
    EXPECT_EQ(e.reference_path.front(), e.start_position);
    EXPECT_EQ(e.reference_path.back(), e.goal());
    EXPECT_EQ(e.instruction_tokens.size(), 200u);
    EXPECT_EQ(std::count(e.instruction_tokens.begin(), e.instruction_tokens.end(), Vocabulary::kUnk), 0);
    EXPECT_EQ(d.vocab.Encode(e.instruction_text, 200), e.instruction_tokens);
    // Sub-instructions are contiguous and cover every waypoint.
    ASSERT_FALSE(e.sub_instructions.empty());
    EXPECT_EQ(e.sub_instructions.front().start_waypoint, 0);
    EXPECT_EQ(e.sub_instructions.back().end_waypoint, static_cast<int>(e.reference_path.size()) - 1);
    for (size_t i = 1; i < e.sub_instructions.size(); ++i)
      EXPECT_EQ(e.sub_instructions[i].start_waypoint, e.sub_instructions[i - 1].end_waypoint);
    const auto& g = gt.at(e.episode_id);
    EXPECT_EQ(g.locations.front(), e.start_position);
    EXPECT_EQ(g.actions.back(), 0);  // STOP last
    EXPECT_EQ(g.forward_steps, static_cast<int>(g.locations.size()) - 1);
    EXPECT_EQ(std::count(g.actions.begin(), g.actions.end(), 1), g.forward_steps);
    for (size_t i = 1; i < g.locations.size(); ++i) {
      Vec3 step = g.locations[i] - g.locations[i - 1];
      EXPECT_LE(std::hypot(step.x(), step.z()), 0.25f + 1e-3f);
    }
    EXPECT_LT((g.locations.back() - e.goal()).norm(), 0.5f + 0.25f);
  }
}

TEST_F(GeneratedDataset, ManyRoutesDifferFromTheShortestPath) {
  const int total = summary_->episodes[0] + summary_->episodes[1] + summary_->episodes[2];
  EXPECT_GE(summary_->below_08, total / 4) << summary_->below_08 << " of " << total;
  EXPECT_EQ(summary_->unknown_tokens, 0);
}

TEST_F(GeneratedDataset, SameSeedSameBytes) {
  std::string again = *dir_ + "_again";
  fs::remove_all(again);
  ASSERT_TRUE(GenerateDataset(Options(again)).ok());
  for (const char* f : {"train/train.json.gz", "train/train_gt.json.gz", "val_unseen/val_unseen.json.gz"}) {
    auto a = core::ReadFile(*dir_ + "/" + f), b = core::ReadFile(again + "/" + f);
    ASSERT_TRUE(a.ok() && b.ok()) << f;
    EXPECT_EQ(*a, *b) << f;
  }
  fs::remove_all(again);
}

// A test split: houses of their own (scenes test_house_*, from seeds no other
// split's formula reaches), generated as val_unseen is; the other splits are the
// same bytes with it or without it, and --test-only writes the same test split
// into a dataset made without one.
TEST_F(GeneratedDataset, ATestSplitHasHousesOfItsOwnAndChangesNoOtherSplit) {
  const std::string with = *dir_ + "_test", only = *dir_ + "_only";
  fs::remove_all(with);
  fs::remove_all(only);
  DatasetOptions o = Options(with);
  o.test_houses = 3;
  o.test_episodes_per_house = 2;
  o.test_seed = 4;
  auto s = GenerateDataset(o);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->episodes[3], 6);
  EXPECT_EQ(s->episodes[0], summary_->episodes[0]);
  for (const char* f : {"train/train.json.gz", "train/train_gt.json.gz", "val_seen/val_seen.json.gz",
                        "val_unseen/val_unseen.json.gz", "val_unseen/val_unseen_gt.json.gz"}) {
    auto a = core::ReadFile(*dir_ + "/" + f), b = core::ReadFile(with + "/" + f);
    ASSERT_TRUE(a.ok() && b.ok()) << f;
    EXPECT_EQ(*a, *b) << f << " changed with a test split";
  }
  std::set<std::string> other_scenes, ids;
  for (const char* split : {"train", "val_seen", "val_unseen"}) {
    auto d = LoadDataset(SplitPath(with, split));
    ASSERT_TRUE(d.ok()) << d.status().ToString();
    for (const auto& e : d->episodes) {
      other_scenes.insert(e.scene_id);
      ids.insert(e.episode_id);
    }
  }
  auto test = LoadDataset(SplitPath(with, "test"));
  ASSERT_TRUE(test.ok()) << test.status().ToString();
  ASSERT_EQ(test->episodes.size(), 6u);
  std::set<std::string> test_scenes;
  for (const auto& e : test->episodes) {
    test_scenes.insert(e.scene_id);
    EXPECT_TRUE(ids.insert(e.episode_id).second) << "episode id " << e.episode_id << " also in another split";
    EXPECT_FALSE(other_scenes.count(e.scene_id)) << e.scene_id;
    EXPECT_TRUE(fs::exists(fs::path(with) / "scenes" / e.scene_id)) << e.scene_id;
  }
  EXPECT_EQ(test_scenes, (std::set<std::string>{"procedural/test_house_4000/test_house_4000.glb",
                                                "procedural/test_house_4001/test_house_4001.glb",
                                                "procedural/test_house_4002/test_house_4002.glb"}));
  // The same test split into the dataset made without one.
  fs::copy(*dir_, only, fs::copy_options::recursive);
  DatasetOptions t = Options(only);
  t.test_only = true;
  t.test_houses = 3;
  t.test_episodes_per_house = 2;
  t.test_seed = 4;
  auto st = GenerateDataset(t);
  ASSERT_TRUE(st.ok()) << st.status().ToString();
  EXPECT_EQ(st->episodes[0], 0);
  for (const char* f : {"test/test.json.gz", "test/test_gt.json.gz", "train/train.json.gz"}) {
    auto a = core::ReadFile(with + "/" + f), b = core::ReadFile(only + "/" + f);
    ASSERT_TRUE(a.ok() && b.ok()) << f;
    EXPECT_EQ(*a, *b) << f;
  }
  // A test house too small for its routes is skipped (no scene left behind) and the
  // next one taken: with routes of at least 14 m, some of these houses cannot hold one.
  DatasetOptions far = Options(*dir_ + "_far");
  far.test_only = true;
  far.test_houses = 3;
  far.test_episodes_per_house = 2;
  far.generator.min_geodesic = 14.0f;
  auto sf = GenerateDataset(far);
  ASSERT_TRUE(sf.ok()) << sf.status().ToString();
  EXPECT_EQ(sf->episodes[3], 6);
  EXPECT_FALSE(sf->test_skipped.empty());
  std::set<std::string> far_scenes;
  auto far_test = LoadDataset(SplitPath(far.out_dir, "test"));
  ASSERT_TRUE(far_test.ok()) << far_test.status().ToString();
  for (const auto& e : far_test->episodes) far_scenes.insert(e.scene_id);
  EXPECT_EQ(far_scenes.size(), 3u);
  for (int k : sf->test_skipped) {
    const std::string name = "test_house_" + std::to_string(k);
    EXPECT_FALSE(fs::exists(fs::path(far.out_dir) / "scenes" / "procedural" / name)) << name;
    EXPECT_FALSE(far_scenes.count("procedural/" + name + "/" + name + ".glb")) << name;
  }
  fs::remove_all(far.out_dir);
  // Out of range: more than 1000 houses in a family, a seed whose houses would reach the test seeds.
  DatasetOptions bad = Options(*dir_ + "_bad");
  bad.test_houses = 1001;
  EXPECT_EQ(GenerateDataset(bad).status().code(), core::StatusCode::kInvalidArgument);
  bad = Options(*dir_ + "_bad");
  bad.seed = kMaxDatasetSeed + 1;
  EXPECT_EQ(GenerateDataset(bad).status().code(), core::StatusCode::kInvalidArgument);
  EXPECT_LT(kMaxDatasetSeed * kHousesPerSeed + kHousesPerSeed - 1, kTestHouseSeeds);  // disjoint by construction
  fs::remove_all(with);
  fs::remove_all(only);
}

eval::EvalSummary EvalOracle(const std::string& dir, const std::string& name, bool detours_only,
                             const DatasetSummary&) {
  auto split = std::move(eval::OpenSplit(dir, "train", "", /*require_gt=*/true)).value();
  const auto& d = split.split.data;
  const auto& gt = split.split.gt;
  auto spec = *oracle::ParseOracle(name);
  eval::EvalOptions opt;
  opt.progress = false;
  auto results = *eval::RunSplit(split, eval::OracleAgentFactory(spec), opt);
  if (detours_only) {
    // Keep the episodes whose reference is far from the shortest path.
    std::vector<eval::EpisodeResult> kept;
    for (size_t i = 0; i < results.size(); ++i) {
      auto world = *split.worlds->Get(d.episodes[i].scene_id);
      auto shortest =
          FollowRoute(world, {d.episodes[i].start_position, d.episodes[i].StartQuat()}, {d.episodes[i].goal()});
      if (shortest.ok() && metrics::Ndtw(shortest->locations, gt.at(d.episodes[i].episode_id).locations) < 0.8)
        kept.push_back(results[i]);
    }
    results = kept;
  }
  return eval::Summarize(results);
}

TEST_F(GeneratedDataset, LawOraclesFollowTheReferenceAndTheGoalOracleDoesNot) {
  for (const char* name : {"law-pano", "law-step"}) {
    auto s = EvalOracle(*dir_, name, false, *summary_);
    EXPECT_EQ(s.errors, 0) << name;
    EXPECT_GE(s.means.success, 0.97) << name;
    EXPECT_GE(s.means.ndtw, 0.95) << name;
  }
  auto law = EvalOracle(*dir_, "law-pano", true, *summary_);
  auto goal = EvalOracle(*dir_, "goal", true, *summary_);
  ASSERT_GT(law.means.episodes, 5u);
  EXPECT_GE(goal.means.success, 0.97);                // it still reaches the goal ...
  EXPECT_LT(goal.means.ndtw, law.means.ndtw - 0.15);  // ... but not along the described way
  EXPECT_LT(goal.means.wa, law.means.wa - 0.15);
}

TEST(DatasetPreset, NamesSetTheGenerator) {
  GeneratorOptions o;
  ASSERT_TRUE(ApplyPreset("r2r-like", &o).ok());
  EXPECT_FALSE(o.validate_law);
  EXPECT_FLOAT_EQ(o.detour_share, 0.06f);
  EXPECT_FLOAT_EQ(o.shortest_min_ndtw, o.detour_max_ndtw);
  EXPECT_TRUE(std::isinf(o.min_progress) && o.min_progress < 0);
  ASSERT_TRUE(ApplyPreset("benchmark", &o).ok());
  EXPECT_TRUE(o.validate_law);
  EXPECT_FLOAT_EQ(o.detour_share, GeneratorOptions{}.detour_share);
  auto bad = ApplyPreset("r2r", &o);
  EXPECT_EQ(bad.code(), core::StatusCode::kInvalidArgument);
  EXPECT_NE(bad.ToString().find("'r2r'"), std::string::npos) << bad.ToString();
}

// The r2r-like preset: only detours lie below nDTW(shortest, reference) 0.8,
// and without the oracle filter the strays are counted, consistently with the
// LAW oracles run as agents over the written split.
TEST(DatasetPreset, R2rLikeKeepsLowNdtwToTheDetoursAndCountsStrays) {
  const std::string dir = (fs::temp_directory_path() / ("law_gen_r2r_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  DatasetOptions o = Options(dir);
  o.val_unseen_houses = 0;
  o.val_episodes_per_house = 0;
  o.episodes_per_house = 40;
  ASSERT_TRUE(ApplyPreset("r2r-like", &o.generator).ok());
  auto s = GenerateDataset(o);
  ASSERT_TRUE(s.ok()) << s.status().ToString();
  EXPECT_EQ(s->episodes[0], 120);
  EXPECT_EQ(s->detours, 6);  // the quota, per house: round(0.06 * 40) = 2
  EXPECT_EQ(s->below_08, s->detours);
  auto split = std::move(eval::OpenSplit(dir, "train", "", /*require_gt=*/true)).value();
  for (const char* name : {"law-pano", "law-step"}) {
    eval::EvalOptions opt;
    opt.progress = false;
    auto results = *eval::RunSplit(split, eval::OracleAgentFactory(*oracle::ParseOracle(name)), opt);
    int strays = 0;
    for (const auto& r : results) strays += !r.status.ok() || !r.metrics.success || r.metrics.ndtw < 0.85;
    EXPECT_EQ(strays, std::string(name) == "law-pano" ? s->pano_strays : s->step_strays) << name;
  }
  fs::remove_all(dir);
}

TEST(NavGraph, NodesAreSpacedAndEdgesWalkable) {
  scene::HouseOptions ho;
  ho.seed = 9;
  auto w = *sim::World::FromScene(*scene::GenerateHouse(ho));
  NavGraph g = NavGraph::Build(*w->scene().semantics, w->navmesh());
  ASSERT_GE(g.size(), 10);
  int doorways = 0;
  for (int i = 0; i < g.size(); ++i) {
    doorways += g.node(i).door >= 0;
    for (int j = i + 1; j < g.size(); ++j) EXPECT_GE((g.node(i).position - g.node(j).position).norm(), 0.9f);
    for (auto [j, len] : g.neighbours(i)) {
      float e = (g.node(i).position - g.node(j).position).norm();
      EXPECT_LE(len, e * 1.02f + 0.05f);  // straight segment
      EXPECT_LE(e, 3.2f);
    }
  }
  EXPECT_GE(doorways, static_cast<int>(w->scene().semantics->doors.size()) / 2);
  // Connected: a route between any two nodes.
  for (int j = 1; j < g.size(); ++j) EXPECT_FALSE(g.Route(0, j).empty());
}

}  // namespace
}  // namespace law::datagen
