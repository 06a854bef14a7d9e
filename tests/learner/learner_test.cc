#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/config/train_config.h"
#include "learner/batch.h"
#include "learner/run_dir.h"
#include "learner/schedule.h"

namespace law::learner {
namespace {

namespace fs = std::filesystem;

fs::path TempDir(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("law_learner_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  return d;
}

TEST(RunDir, FreshRunGetsARandomIdThatResumeKeeps) {
  const std::string dir = TempDir("fresh").string();
  auto a = RunDir::Open(dir, false);
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_NE(a->run_id(), 0u);
  EXPECT_TRUE(fs::is_directory(a->checkpoints_dir()));
  // The directory now holds a run: a fresh start is refused, a resume keeps the id.
  auto again = RunDir::Open(dir, false);
  EXPECT_NE(again.status().message().find("pass --resume"), std::string::npos) << again.status().ToString();
  auto resumed = RunDir::Open(dir, true);
  ASSERT_TRUE(resumed.ok());
  EXPECT_EQ(resumed->run_id(), a->run_id());
  auto other = RunDir::Open(TempDir("other").string(), false);
  ASSERT_TRUE(other.ok());
  EXPECT_NE(other->run_id(), a->run_id());
  // A damaged run.json is an error naming it, never a silent new identity.
  std::ofstream(dir + "/run.json") << "{\"run_id\": \"zz\"}";
  auto damaged = RunDir::Open(dir, true);
  EXPECT_EQ(damaged.status().code(), core::StatusCode::kCorruption);
  EXPECT_NE(damaged.status().message().find("run.json"), std::string::npos);
}

TEST(RunDir, WritesAreCheckedAndNameTheFile) {
  const std::string dir = TempDir("writes").string();
  auto d = RunDir::Open(dir, false);
  ASSERT_TRUE(d.ok());
  ASSERT_TRUE(d->WriteConfig("seed: 1\n").ok());
  ASSERT_TRUE(d->AppendLog("{\"iteration\": 0}").ok());
  ASSERT_TRUE(d->AppendLog("{\"iteration\": 1}").ok());
  std::ifstream log(dir + "/train_log.jsonl");
  std::string l1, l2;
  std::getline(log, l1);
  std::getline(log, l2);
  EXPECT_EQ(l2, "{\"iteration\": 1}");
  // Paths that cannot be written: each write reports its file.
  fs::remove(dir + "/config.yaml");
  fs::create_directories(dir + "/config.yaml");
  fs::remove(dir + "/train_log.jsonl");
  fs::create_directories(dir + "/train_log.jsonl");
  auto c = d->WriteConfig("seed: 2\n");
  EXPECT_EQ(c.code(), core::StatusCode::kIoError);
  EXPECT_NE(c.message().find("config.yaml"), std::string::npos) << c.ToString();
  auto l = d->AppendLog("{}");
  EXPECT_NE(l.message().find("train_log.jsonl"), std::string::npos) << l.ToString();
  EXPECT_EQ(RunDir::Open("/dev/null/run", false).status().code(), core::StatusCode::kIoError);
}

TEST(Batch, RecordBecomesTrainingEpisode) {
  store::TrajectoryRecord t;
  t.instruction_tokens = {4, 5, 0};
  t.depth_size = 2;
  t.rgb_size = 1;
  for (int s = 0; s < 3; ++s) {
    store::StepRecord r;
    r.depth = {uint16_t(s), 1, 2, 3};
    r.rgb = {uint8_t(s), 9, 9};
    r.prev_action = s - 1;
    r.oracle_action = s;
    r.oracle_action_2 = s == 1 ? -1 : 2;  // one step without a second label: none kept
    r.progress = 0.5f * s;
    t.steps.push_back(r);
  }
  auto e = ToEpisodeData(t);
  EXPECT_EQ(e.steps, 3);
  EXPECT_EQ(e.tokens, t.instruction_tokens);
  EXPECT_EQ(e.depth, (std::vector<uint16_t>{0, 1, 2, 3, 1, 1, 2, 3, 2, 1, 2, 3}));
  EXPECT_EQ(e.rgb, (std::vector<uint8_t>{0, 9, 9, 1, 9, 9, 2, 9, 9}));
  EXPECT_EQ(e.prev_action, (std::vector<int>{-1, 0, 1}));
  EXPECT_EQ(e.oracle_action, (std::vector<int>{0, 1, 2}));
  EXPECT_TRUE(e.oracle_action_2.empty());
  EXPECT_EQ(e.progress, (std::vector<float>{0, 0.5f, 1.0f}));
  t.steps[1].oracle_action_2 = 3;
  EXPECT_EQ(ToEpisodeData(t).oracle_action_2, (std::vector<int>{2, 3, 2}));
}

TEST(DaggerSchedule, SupervisionSwitchesAndCompletion) {
  auto c = *config::TrainConfig::FromYaml(
      "dagger:\n  supervision: goal->goal+law-pano\n  switch_iteration: 2\n  update_size: 7\n  iterations: 3\n");
  DaggerSchedule s(c);
  EXPECT_EQ(s.Supervision(0), "goal");
  EXPECT_EQ(s.Supervision(1), "goal");
  EXPECT_EQ(s.Supervision(2), "goal+law-pano");
  EXPECT_FALSE(s.CollectionComplete(0, 6));
  EXPECT_TRUE(s.CollectionComplete(0, 7));
  EXPECT_EQ(s.UpdateSize(0), 7);  // no teacher-forcing phase of its own
  EXPECT_EQ(s.Epochs(0), 4);
  EXPECT_EQ(s.FirstDraw(2), 14u);
  EXPECT_FALSE(s.Finished(2));
  EXPECT_TRUE(s.Finished(3));
  EXPECT_DOUBLE_EQ(s.Beta(0), 1.0);          // teacher forcing
  EXPECT_DOUBLE_EQ(s.Beta(2), 0.75 * 0.75);  // VLN-CE's p = 0.75
}

TEST(DaggerSchedule, OnePauseRuleForBothModes) {
  // Teacher forcing collects 250, the iterations after it 100 each.
  const char* dagger = "dagger:\n  update_size: 100\n  tf_episodes: 250\n  iterations: 4\n";
  DaggerSchedule sync(*config::TrainConfig::FromYaml(std::string(dagger) + "service:\n  mode: sync\n"));
  EXPECT_FALSE(sync.Pause(0, /*training=*/false, 249));
  EXPECT_TRUE(sync.Pause(0, false, 250));  // iteration 0's episodes are in: pause, drain, train
  EXPECT_TRUE(sync.Pause(1, false, 100));
  EXPECT_FALSE(sync.Pause(0, /*training=*/true, 1000));  // paused already: nothing collects while it trains
  DaggerSchedule async(*config::TrainConfig::FromYaml(std::string(dagger) + "service:\n  mode: async\n"));
  EXPECT_FALSE(async.Pause(0, false, 1000));  // collecting: never paused
  EXPECT_FALSE(async.Pause(0, true, 99));     // training 0: iteration 1's 100 are not all in
  EXPECT_TRUE(async.Pause(0, true, 100));
  EXPECT_FALSE(async.Pause(1, true, 99));
  EXPECT_TRUE(async.Pause(1, true, 100));
}

TEST(DaggerSchedule, TeacherForcingPhaseHasItsOwnSizeAndEpochs) {
  auto c = *config::TrainConfig::FromYaml(
      "dagger:\n  update_size: 100\n  epochs: 3\n  tf_episodes: 250\n  tf_epochs: 8\n  iterations: 4\n");
  DaggerSchedule s(c);
  EXPECT_EQ(s.UpdateSize(0), 250);
  EXPECT_EQ(s.UpdateSize(1), 100);
  EXPECT_EQ(s.Epochs(0), 8);
  EXPECT_EQ(s.Epochs(3), 3);
  EXPECT_FALSE(s.CollectionComplete(0, 249));
  EXPECT_TRUE(s.CollectionComplete(0, 250));
  EXPECT_TRUE(s.CollectionComplete(1, 100));
  // Draws run on: iteration 2 starts after 250 + 100.
  EXPECT_EQ(s.FirstDraw(0), 0u);
  EXPECT_EQ(s.FirstDraw(1), 250u);
  EXPECT_EQ(s.FirstDraw(2), 350u);
  // tf_epochs 0 is a real choice (collect, train nothing), -1 means `epochs`.
  auto z = *config::TrainConfig::FromYaml("dagger:\n  tf_epochs: 0\n");
  EXPECT_EQ(DaggerSchedule(z).Epochs(0), 0);
  EXPECT_FALSE(config::TrainConfig::FromYaml("dagger:\n  tf_epochs: -2\n").ok());
  EXPECT_FALSE(config::TrainConfig::FromYaml("dagger:\n  tf_episodes: -1\n").ok());
}

}  // namespace
}  // namespace law::learner
