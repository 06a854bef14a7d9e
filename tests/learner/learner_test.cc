#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "actor/collector.h"
#include "common/core/process.h"
#include "common/episodes/generator.h"
#include "common/store/checkpoint.h"
#include "learner/dagger_trainer.h"
#include "learner/policy_agent.h"
#include "tests/testing/fixtures.h"

namespace law::learner {
namespace {

namespace fs = std::filesystem;

// These tests train, as `law train` does, with the same process tuning
// (common/core/process.h).
class TrainingProcess : public ::testing::Environment {
 public:
  void SetUp() override { core::TuneProcessForPolicy(); }
};
const auto* const kTrainingProcess = ::testing::AddGlobalTestEnvironment(new TrainingProcess);

TEST(TrainConfig, YamlOverridesAndStrictKeys) {
  auto c = TrainConfig::FromYaml("seed: 4\ndagger:\n  iterations: 3\n  p: 0.5\npolicy:\n  hidden: 64\n", {"dagger.epochs=2", "collect.envs=2"});
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->seed, 4u);
  EXPECT_EQ(c->iterations, 3);
  EXPECT_EQ(c->epochs, 2);
  EXPECT_EQ(c->envs, 2);
  EXPECT_EQ(c->policy.hidden, 64);
  EXPECT_EQ(c->update_size, 5000);  // VLN-CE default kept
  EXPECT_DOUBLE_EQ(c->lr, 2.5e-4);
  EXPECT_DOUBLE_EQ(c->BetaAt(0), 1.0);
  EXPECT_DOUBLE_EQ(c->BetaAt(3), 0.125);
  auto again = TrainConfig::FromYaml(c->ToYaml());
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->ToYaml(), c->ToYaml());
  auto unknown = TrainConfig::FromYaml("dagger:\n  iteratons: 3\n");
  EXPECT_NE(unknown.status().message().find("'dagger.iteratons'"), std::string::npos) << unknown.status().ToString();
  auto bad = TrainConfig::FromYaml("dagger:\n  iterations: many\n");
  EXPECT_NE(bad.status().message().find("dagger.iterations"), std::string::npos) << bad.status().ToString();
  EXPECT_FALSE(TrainConfig::FromYaml("dagger:\n  p: 1.5\n").ok());
  EXPECT_FALSE(TrainConfig::FromYaml("seed: 1", {"nokey"}).ok());
  EXPECT_FALSE(TrainConfig::FromYaml("[1, 2").ok());
}

TEST(TrainConfig, SupervisionSchedules) {
  auto c = *TrainConfig::FromYaml("dagger:\n  supervision: goal->goal+law-pano\n  switch_iteration: 2\n");
  EXPECT_EQ(c.SupervisionAt(0), "goal");
  EXPECT_EQ(c.SupervisionAt(1), "goal");
  EXPECT_EQ(c.SupervisionAt(2), "goal+law-pano");
  auto both = actor::ParseSupervision("goal+law-pano");
  ASSERT_TRUE(both.ok());
  EXPECT_EQ(both->mix, actor::Supervision::Mix::kBoth);
  EXPECT_EQ(both->Name(), "goal+law-pano");
  auto either = actor::ParseSupervision("goal|law-4");
  ASSERT_TRUE(either.ok());
  EXPECT_EQ(either->mix, actor::Supervision::Mix::kEither);
  EXPECT_EQ(either->second->n, 4);
  EXPECT_FALSE(actor::ParseSupervision("goal+nothing").ok());
}

// A short DAgger run must beat a forward-only and a random agent on SR.
TEST(Dagger, ShortRunBeatsForwardOnlyAndRandomAgents) {
  const std::string dir = (fs::temp_directory_path() / ("law_learn_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  episodes::DatasetOptions d;
  d.out_dir = dir + "/data";
  d.houses = 3;
  d.val_unseen_houses = 0;
  d.episodes_per_house = 30;
  d.val_episodes_per_house = 8;
  d.seed = 11;
  d.two_floor_every = 0;
  d.vocab_path = testing::R2RPath("val_seen/val_seen.json.gz");
  ASSERT_TRUE(episodes::GenerateDataset(d).ok());

  auto cfg = TrainConfig::FromYaml(
      "seed: 1\n"
      "policy: {hidden: 64, text_hidden: 32, depth_size: 32, rgb_size: 32, depth_channels: 16, rgb_channels: 16,"
      " spatial_embed: 8, depth_out: 16, rgb_out: 16}\n"
      "dagger: {iterations: 3, update_size: 60, epochs: 6, batch_size: 5, lr: 1.0e-3, p: 0.5, supervision: law-pano}\n"
      "collect: {envs: 6, max_steps: 200}\n",
      {"dataset.dir=" + d.out_dir, "policy.glove=" + testing::R2RPath("embeddings.json.gz")});
  ASSERT_TRUE(cfg.ok()) << cfg.status().ToString();
  RunOptions opt;
  opt.run_dir = dir + "/run";
  auto run = RunDagger(*cfg, opt);
  ASSERT_TRUE(run.ok()) << run.status().ToString();
  EXPECT_EQ(run->iterations_done, 3);
  EXPECT_EQ(run->dataset, 180u);

  auto ckpt = store::LoadLatestCheckpoint(opt.run_dir + "/checkpoints");
  ASSERT_TRUE(ckpt.ok());
  auto val = *episodes::LoadDataset(episodes::SplitPath(d.out_dir, "val_seen"));
  auto gt = *episodes::LoadGroundTruth(episodes::GroundTruthPath(d.out_dir, "val_seen"));
  eval::WorldCache worlds(d.out_dir + "/scenes");
  eval::EvalOptions eo;
  eo.progress = false;
  eo.threads = 2;
  auto pool = *PolicyPool::Create(cfg->policy, ckpt->model, 2);
  auto trained = eval::Summary(*eval::RunSplit(val, &gt, worlds,
      [pool](const sim::World&, const episodes::Episode& ep, const episodes::GroundTruth*) { return pool->MakeAgent(ep); }, eo));
  auto forward = eval::Summary(*eval::RunSplit(val, &gt, worlds,
      [](const sim::World&, const episodes::Episode&, const episodes::GroundTruth*) -> core::Result<eval::AgentFn> {
        return eval::AgentFn([](const sim::Simulator&) -> core::Result<sim::Action> { return sim::Action::kMoveForward; });
      }, eo));
  auto random = eval::Summary(*eval::RunSplit(val, &gt, worlds,
      [](const sim::World&, const episodes::Episode& ep, const episodes::GroundTruth*) -> core::Result<eval::AgentFn> {
        auto rng = std::make_shared<core::Rng>(std::hash<std::string>()(ep.episode_id));
        return eval::AgentFn([rng](const sim::Simulator&) -> core::Result<sim::Action> {
          return static_cast<sim::Action>(rng->UniformInt(0, 3));
        });
      }, eo));
  std::printf("val_seen SR: trained %.3f, forward-only %.3f, random %.3f; nDTW trained %.3f forward %.3f random %.3f\n",
              trained["success"], forward["success"], random["success"], trained["ndtw"], forward["ndtw"], random["ndtw"]);
  EXPECT_GE(trained["success"], forward["success"] + 0.1);
  EXPECT_GE(trained["success"], random["success"] + 0.1);
  EXPECT_GT(trained["ndtw"], forward["ndtw"]);
  fs::remove_all(dir);
}

}  // namespace
}  // namespace law::learner
