#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <map>
#include <set>

#include "actor/collector.h"
#include "actor/local_dagger.h"
#include "actor/policy_agent.h"
#include "common/core/process.h"
#include "common/datagen/generator.h"
#include "common/store/checkpoint.h"
#include "tests/testing/fixtures.h"

namespace law::actor {
namespace {

namespace fs = std::filesystem;
using learner::TrainConfig;

// These tests run the policy as `law` does: the same process tuning
// (common/core/process.h: allocator, BLAS threads).
class TrainingProcess : public ::testing::Environment {
 public:
  void SetUp() override { core::TuneProcessForPolicy(); }
};
const auto* const kTrainingProcess = ::testing::AddGlobalTestEnvironment(new TrainingProcess);

TEST(Supervision, ParsesSingleAndMixtures) {
  auto both = ParseSupervision("goal+law-pano");
  ASSERT_TRUE(both.ok());
  EXPECT_EQ(both->mix, Supervision::Mix::kBoth);
  EXPECT_EQ(both->Name(), "goal+law-pano");
  auto either = ParseSupervision("goal|law-4");
  ASSERT_TRUE(either.ok());
  EXPECT_EQ(either->mix, Supervision::Mix::kEither);
  EXPECT_EQ(either->second->n, 4);
  EXPECT_FALSE(ParseSupervision("goal+nothing").ok());
}

// One small generated house shared by the collector tests.
class CollectorTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string((fs::temp_directory_path() / ("law_collector_" + std::to_string(::getpid()))).string());
    datagen::DatasetOptions d;
    d.out_dir = *dir_;
    d.houses = 1;
    d.val_unseen_houses = 0;
    d.episodes_per_house = 5;
    d.val_episodes_per_house = 0;
    d.seed = 21;
    d.two_floor_every = 0;
    d.vocab_path = testing::R2RPath("val_seen/val_seen.json.gz");
    auto s = datagen::GenerateDataset(d);
    setup_ = new core::Status(s.ok() ? core::Status::Ok() : s.status());
  }
  // A failed set-up fails every test (gtest would only skip them).
  void SetUp() override { ASSERT_TRUE(setup_->ok()) << setup_->ToString(); }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete setup_;
  }
  static eval::SplitWorlds Split() { return std::move(eval::OpenSplit(*dir_, "train")).value(); }
  static policy::PolicyConfig SmallPolicy() {
    policy::PolicyConfig c;
    c.hidden = 16;
    c.text_hidden = 8;
    c.depth_size = c.rgb_size = 16;
    c.depth_channels = c.rgb_channels = 4;
    c.spatial_embed = 2;
    c.depth_out = c.rgb_out = 4;
    return c;
  }
  // Steps until idle, swapping in `swap_version` after `swap_after` steps (0 = never).
  static std::vector<store::TrajectoryRecord> RunToIdle(Collector& c, int swap_after = 0, uint64_t swap_version = 0) {
    std::vector<store::TrajectoryRecord> out;
    for (int step = 1; !c.idle(); ++step) {
      EXPECT_TRUE(c.Step(&out).ok());
      if (step == swap_after) c.SetPolicyVersion(swap_version);
      if (step > 10000) break;
    }
    return out;
  }
  static std::string* dir_;
  static core::Status* setup_;
};
std::string* CollectorTest::dir_ = nullptr;
core::Status* CollectorTest::setup_ = nullptr;

IterationPlan Plan(int iteration, int64_t episodes, double beta = 1.0) {
  IterationPlan p;
  p.iteration = iteration;
  p.beta = beta;
  p.supervision = *ParseSupervision("law-pano");
  p.first_draw = static_cast<uint64_t>(iteration) * static_cast<uint64_t>(episodes);
  p.episodes = episodes;
  return p;
}

TEST_F(CollectorTest, StepsUntilThePlanIsDoneAndKeysEveryDraw) {
  auto split = Split();
  CollectorOptions o;
  o.envs = 3;
  o.threads = 2;
  o.max_steps = 60;
  o.seed = 5;
  o.actor_id = 2;
  o.run_id = 77;
  Collector c(split, nullptr, 16, 16, o);
  ASSERT_TRUE(c.Begin(Plan(1, 7)).ok());
  EXPECT_EQ(c.running(), 3);
  auto recs = RunToIdle(c);
  ASSERT_EQ(recs.size(), 7u);
  std::set<uint64_t> seqs;
  std::multiset<std::string> ids;
  for (const auto& r : recs) {
    seqs.insert(r.seq);
    ids.insert(r.episode_id);
    EXPECT_EQ(r.actor_id, 2u);
    EXPECT_EQ(r.run_id, 77u);
    EXPECT_EQ(r.dagger_iteration, 1);
    EXPECT_EQ(r.depth_size, 16);
    ASSERT_FALSE(r.steps.empty());
    EXPECT_EQ(r.steps[0].prev_action, -1);
    EXPECT_EQ(r.steps[0].depth.size(), 256u);
    EXPECT_EQ(r.steps[0].rgb.size(), 768u);
    for (size_t t = 0; t < r.steps.size(); ++t) {
      EXPECT_EQ(r.steps[t].taken_action, r.steps[t].oracle_action);  // beta 1: the expert acts
      if (t > 0) EXPECT_EQ(r.steps[t].prev_action, r.steps[t - 1].taken_action);
    }
  }
  for (uint64_t j = 7; j < 14; ++j) EXPECT_TRUE(seqs.count(j)) << j;  // plan 1 of 7: draws 7..13
  EXPECT_EQ(c.next_draw(), 14u);                                      // where a following plan continues
  // 5 episodes: draws 7..13 of the endless sequence cover passes 1 and 2; no episode
  // appears 3 times in 7 draws over two passes of 5.
  for (const auto& id : ids) EXPECT_LE(ids.count(id), 2u);
  // Every phase took time (no policy here: no inference).
  EXPECT_GT(c.times().render_step, 0);
  EXPECT_GT(c.times().label, 0);
  EXPECT_EQ(c.times().inference, 0);
  // Drain: the running episodes finish, no new one starts.
  ASSERT_TRUE(c.Begin(Plan(2, 7)).ok());
  std::vector<store::TrajectoryRecord> out;
  ASSERT_TRUE(c.Step(&out).ok());
  c.Drain();
  auto rest = RunToIdle(c);
  EXPECT_EQ(out.size() + rest.size(), 3u);  // the three slots' episodes only
}

TEST_F(CollectorTest, RecordedViewsAreTheViewsAtTheRecordedPoses) {
  // What the policy trains on must be what an evaluation agent sees at the same pose.
  auto split = Split();
  CollectorOptions o;
  o.envs = 2;
  o.max_steps = 20;
  Collector c(split, nullptr, 12, 16, o);  // different depth and RGB sizes
  ASSERT_TRUE(c.Begin(Plan(0, 2)).ok());
  auto recs = RunToIdle(c);
  ASSERT_EQ(recs.size(), 2u);
  for (const auto& r : recs) {
    auto world = *split.worlds->Get(r.scene_id);
    for (size_t t = 0; t < r.steps.size(); t += 5) {
      const auto& s = r.steps[t];
      std::vector<float> depth(12 * 12);
      std::vector<uint8_t> rgb(16 * 16 * 3);
      ASSERT_TRUE(render::RenderRgbd(world->renderer(), s.pose, 12, 16, 90, depth.data(), rgb.data()).ok());
      ASSERT_EQ(s.depth.size(), depth.size());
      for (size_t i = 0; i < depth.size(); ++i) ASSERT_EQ(s.depth[i], store::QuantizeDepth(depth[i])) << t << " " << i;
      ASSERT_EQ(s.rgb, rgb) << "step " << t;
    }
  }
}

TEST_F(CollectorTest, SkippedDrawsAreNotCollectedAgainAndTheOrderIsDerived) {
  auto split = Split();
  CollectorOptions o;
  o.envs = 2;
  o.threads = 1;
  o.max_steps = 40;
  o.seed = 9;
  auto collect = [&](std::set<uint64_t> skip, uint32_t actor) {  // draws 0..4
    o.actor_id = actor;
    Collector c(split, nullptr, 16, 16, o);
    auto plan = Plan(0, 5);
    plan.skip = std::move(skip);
    EXPECT_TRUE(c.Begin(plan).ok());
    std::map<uint64_t, std::string> by_draw;
    for (const auto& r : RunToIdle(c)) by_draw[r.seq] = r.episode_id;
    return by_draw;
  };
  auto all = collect({}, 0);
  ASSERT_EQ(all.size(), 5u);
  auto rest = collect({0, 3}, 0);
  ASSERT_EQ(rest.size(), 3u);
  for (const auto& [draw, id] : rest) {
    EXPECT_NE(draw, 0u);
    EXPECT_NE(draw, 3u);
    EXPECT_EQ(id, all[draw]);  // the same draw is the same episode: (seed, actor, pass) only
  }
  EXPECT_NE(collect({}, 1), all);  // another actor, another order
}

TEST_F(CollectorTest, NewWeightsBetweenStepsReachTheEpisodesStartedAfter) {
  auto split = Split();
  auto policy = std::move(policy::Policy::Create(SmallPolicy(), 1)).value();
  CollectorOptions o;
  o.envs = 2;
  o.threads = 1;
  o.max_steps = 30;
  o.seed = 3;
  Collector c(split, policy.get(), 16, 16, o);
  auto plan = Plan(0, 6, /*beta=*/0.0);
  plan.policy_version = 4;
  ASSERT_TRUE(c.Begin(plan).ok());
  // Swap after the first step: both first episodes started at version 4, later ones at 9.
  auto weights = policy->ExportWeights();
  std::vector<store::TrajectoryRecord> out;
  ASSERT_TRUE(c.Step(&out).ok());
  ASSERT_TRUE(policy->ImportWeights(weights).ok());
  c.SetPolicyVersion(9);
  auto rest = RunToIdle(c);
  out.insert(out.end(), rest.begin(), rest.end());
  ASSERT_EQ(out.size(), 6u);
  std::map<uint64_t, uint64_t> version;
  int policy_actions = 0, steps = 0;
  for (const auto& r : out) {
    version[r.seq] = r.policy_version;
    for (const auto& s : r.steps) {
      policy_actions += s.taken_action != s.oracle_action;
      ++steps;
    }
  }
  EXPECT_EQ(version[0], 4u);
  EXPECT_EQ(version[1], 4u);
  for (uint64_t j = 2; j < 6; ++j) EXPECT_EQ(version[j], 9u) << j;
  // beta 0: the (untrained) policy acts, so its actions differ from the oracle's somewhere.
  EXPECT_GT(policy_actions, 0);
  EXPECT_GT(steps, 0);
}

TEST_F(CollectorTest, BetaBelowOneWithoutAPolicyIsRefused) {
  auto split = Split();
  Collector c(split, nullptr, 16, 16, CollectorOptions{});
  auto st = c.Begin(Plan(0, 2, 0.5));
  EXPECT_EQ(st.code(), core::StatusCode::kInvalidArgument);
  EXPECT_NE(st.message().find("needs a policy"), std::string::npos);
  std::vector<store::TrajectoryRecord> out;
  Collector fresh(split, nullptr, 16, 16, CollectorOptions{});
  EXPECT_FALSE(fresh.Step(&out).ok());  // Step before Begin
}

// A short DAgger run must beat a forward-only and a random agent on SR.
TEST(Dagger, ShortRunBeatsForwardOnlyAndRandomAgents) {
  const std::string dir = (fs::temp_directory_path() / ("law_learn_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  datagen::DatasetOptions d;
  d.out_dir = dir + "/data";
  d.houses = 3;
  d.val_unseen_houses = 0;
  d.episodes_per_house = 30;
  d.val_episodes_per_house = 20;  // 60 val_seen episodes: one success is 0.017 SR
  d.seed = 11;
  d.two_floor_every = 0;
  d.vocab_path = testing::R2RPath("val_seen/val_seen.json.gz");
  ASSERT_TRUE(datagen::GenerateDataset(d).ok());

  auto cfg = TrainConfig::FromYaml(
      "seed: 1\n"
      "policy: {hidden: 64, text_hidden: 32, depth_size: 32, rgb_size: 32, depth_channels: 16, rgb_channels: 16,"
      " spatial_embed: 8, depth_out: 16, rgb_out: 16}\n"
      "dagger: {iterations: 3, update_size: 60, epochs: 6, batch_size: 5, lr: 1.0e-3, p: 0.5, supervision: law-pano}\n"
      "collect: {envs: 6, max_steps: 200}\n",
      {"dataset.dir=" + d.out_dir, "policy.glove=" + testing::R2RPath("embeddings.json.gz")});
  ASSERT_TRUE(cfg.ok()) << cfg.status().ToString();
  LocalRunOptions opt;
  opt.run_dir = dir + "/run";
  auto run = RunLocalDagger(*cfg, opt);
  ASSERT_TRUE(run.ok()) << run.status().ToString();
  EXPECT_EQ(run->iterations_done, 3);
  EXPECT_EQ(run->dataset, 180u);

  auto ckpt = store::LoadLatestCheckpoint(opt.run_dir + "/checkpoints");
  ASSERT_TRUE(ckpt.ok());
  auto val = std::move(eval::OpenSplit(d.out_dir, "val_seen")).value();
  eval::EvalOptions eo;
  eo.progress = false;
  eo.threads = 2;
  auto pool = *PolicyPool::Create(cfg->policy, ckpt->model, 2);
  auto trained = eval::Summary(*eval::RunSplit(
      val,
      [pool](const sim::World&, const episodes::Episode& ep, const episodes::GroundTruth*) {
        return pool->MakeAgent(ep);
      },
      eo));
  auto forward = eval::Summary(*eval::RunSplit(
      val,
      [](const sim::World&, const episodes::Episode&, const episodes::GroundTruth*) -> core::Result<eval::AgentFn> {
        return eval::AgentFn(
            [](const sim::Simulator&) -> core::Result<sim::Action> { return sim::Action::kMoveForward; });
      },
      eo));
  auto random = eval::Summary(*eval::RunSplit(
      val,
      [](const sim::World&, const episodes::Episode& ep, const episodes::GroundTruth*) -> core::Result<eval::AgentFn> {
        auto rng = std::make_shared<core::Rng>(std::hash<std::string>()(ep.episode_id));
        return eval::AgentFn([rng](const sim::Simulator&) -> core::Result<sim::Action> {
          return static_cast<sim::Action>(rng->UniformInt(0, agent::kNumActions - 1));
        });
      },
      eo));
  std::printf("val_seen SR: trained %.3f, forward-only %.3f, random %.3f; nDTW trained %.3f forward %.3f random %.3f\n",
              trained["success"], forward["success"], random["success"], trained["ndtw"], forward["ndtw"],
              random["ndtw"]);
  EXPECT_GE(trained["success"], forward["success"] + 0.1);
  EXPECT_GE(trained["success"], random["success"] + 0.1);
  EXPECT_GT(trained["ndtw"], forward["ndtw"]);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace law::actor
