// The one DAgger iteration loop (learner/dagger_driver.cc) with collection
// faked by the test: what it trains on, the train log, the checkpoint retry,
// and that weights that are not finite are never checkpointed or published.
#include "learner/dagger_driver.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "common/core/crash_point.h"
#include "common/core/process.h"
#include "learner/open_run.h"
#include "tests/testing/policy_fixtures.h"

namespace law::learner {
namespace {

namespace fs = std::filesystem;

std::string RunDirPath(const std::string& name) {
  fs::path d = fs::temp_directory_path() / ("law_driver_test_" + std::to_string(::getpid())) / name;
  fs::remove_all(d);
  return d.string();
}

store::TrajectoryRecord Episode(int i) {
  store::TrajectoryRecord t;
  t.episode_id = std::to_string(i);
  t.instruction_tokens = {2 + i % 40, 3, 4, 0};
  t.depth_size = t.rgb_size = 16;
  t.seq = static_cast<uint64_t>(i);
  t.success = i % 2 == 0;
  for (int s = 0; s < 3; ++s) {
    store::StepRecord r;
    r.depth.assign(256, static_cast<uint16_t>(100 * i + s));
    r.rgb.assign(768, static_cast<uint8_t>(i + s));
    r.prev_action = s == 0 ? -1 : 1;
    r.oracle_action = r.taken_action = s == 2 ? 0 : 1 + (i + s) % 3;
    r.progress = 0.4f * static_cast<float>(s);
    t.steps.push_back(r);
  }
  return t;
}

// Collection as the test wants it: `per_iteration` episodes appended to the store.
class FakeCollection : public IterationHooks {
 public:
  FakeCollection(store::TrajectoryStore& store, int per_iteration) : store_(store), n_(per_iteration) {}
  core::Result<CollectReport> Collect(const IterationStart& it, bool*) override {
    CollectReport r;
    for (int k = 0; k < n_; ++k) {
      auto e = Episode(next_++);
      LAW_RETURN_IF_ERROR(store_.Append(store::EncodeTrajectory(e)));
      ++r.collected;
      r.successes += e.success;
    }
    betas.push_back(it.beta);
    return r;
  }
  core::Status Publish(const store::Checkpoint& state) override {
    published.push_back(state.policy_version);
    return core::Status::Ok();
  }
  std::vector<double> betas;
  std::vector<uint64_t> published;

 protected:
  store::TrajectoryStore& store() { return store_; }

 private:
  store::TrajectoryStore& store_;
  int n_, next_ = 0;
};

config::TrainConfig Config() {
  config::TrainConfig c;
  c.policy = testing::TinyPolicy();
  c.iterations = 3;
  c.update_size = 4;
  c.epochs = 1;
  c.batch_size = 2;
  c.p = 0.5;
  c.checkpoint_retry_seconds = 0.05;
  return c;
}

std::vector<nlohmann::json> TrainLog(const std::string& dir) {
  std::vector<nlohmann::json> out;
  std::ifstream in(dir + "/train_log.jsonl");
  for (std::string line; std::getline(in, line);) out.push_back(nlohmann::json::parse(line));
  return out;
}

TEST(DaggerDriver, RunsTheScheduleAndLogsEveryIteration) {
  core::TuneProcessForPolicy();
  const auto cfg = Config();
  const std::string dir = RunDirPath("schedule");
  auto run = std::move(OpenRun(cfg, dir, false, false)).value();
  DaggerDriver driver(cfg, *run.dir, *run.store, *run.policy, *run.checkpointer, run.state);
  FakeCollection hooks(*run.store, 4);
  ASSERT_TRUE(driver.Run(hooks).ok());
  EXPECT_FALSE(driver.stopped());
  EXPECT_EQ(hooks.betas, (std::vector<double>{1.0, 0.5, 0.25}));  // beta = p^i
  EXPECT_EQ(hooks.published, (std::vector<uint64_t>{1, 2, 3}));
  EXPECT_EQ(driver.policy_version(), 3u);
  EXPECT_EQ(driver.trained_records(), 12u);
  const auto log = TrainLog(dir);
  ASSERT_EQ(log.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(log[i]["iteration"], i);
    EXPECT_EQ(log[i]["dataset"], 4 * (i + 1));  // DAgger: the whole aggregate each time
    EXPECT_EQ(log[i]["collected"], 4);
    EXPECT_DOUBLE_EQ(log[i]["collected_success"].get<double>(), 0.5);
    EXPECT_EQ(log[i]["train_samples"], 3 * 4 * (i + 1));
    EXPECT_EQ(log[i]["checkpoint_attempts"], 1);
    EXPECT_EQ(log[i]["weights_restored"], false);
  }
  // The keys both law train and law-learner write (docs/ARCHITECTURE.md, "train_log.jsonl").
  std::vector<std::string> keys;
  for (auto it = log[0].begin(); it != log[0].end(); ++it) keys.push_back(it.key());
  EXPECT_EQ(keys, (std::vector<std::string>{"accuracy",
                                            "beta",
                                            "checkpoint_attempts",
                                            "checkpoint_seconds",
                                            "clipped_updates",
                                            "collect_seconds",
                                            "collected",
                                            "collected_success",
                                            "dataset",
                                            "drain_seconds",
                                            "excluded_stale",
                                            "feature_cache_bytes",
                                            "feature_cache_hits",
                                            "feature_cache_records",
                                            "grad_norm_max",
                                            "grad_norm_mean",
                                            "grad_norm_p99",
                                            "iteration",
                                            "last_epoch_accuracy",
                                            "last_epoch_loss",
                                            "loss",
                                            "lr",
                                            "policy_version",
                                            "skipped_records",
                                            "skipped_updates",
                                            "supervision",
                                            "train_samples",
                                            "train_seconds",
                                            "train_threads",
                                            "trained_records",
                                            "weights_restored"}));
  // Resumed, the schedule is done: nothing more is collected.
  auto again = std::move(OpenRun(cfg, dir, true, false)).value();
  EXPECT_EQ(again.state.iteration, 3u);
  DaggerDriver resumed(cfg, *again.dir, *again.store, *again.policy, *again.checkpointer, again.state);
  FakeCollection none(*again.store, 4);
  ASSERT_TRUE(resumed.Run(none).ok());
  EXPECT_TRUE(none.betas.empty());
}

// Collection that also puts a record training cannot use into the store (no
// step at all: an older build's, or a bug's), as a learner could find it.
class PoisonedCollection : public FakeCollection {
 public:
  using FakeCollection::FakeCollection;
  core::Result<CollectReport> Collect(const IterationStart& it, bool* stopped) override {
    if (it.iteration == 0) {
      auto bad = Episode(99);
      bad.steps.clear();
      LAW_RETURN_IF_ERROR(store().Append(store::EncodeTrajectory(bad)));
    }
    return FakeCollection::Collect(it, stopped);
  }
};

TEST(DaggerDriver, ARecordTrainingCannotUseNeverFailsAnIterationOrAResume) {
  auto cfg = Config();
  cfg.iterations = 1;
  const std::string dir = RunDirPath("unusable");
  {
    auto run = std::move(OpenRun(cfg, dir, false, false)).value();
    DaggerDriver driver(cfg, *run.dir, *run.store, *run.policy, *run.checkpointer, run.state);
    PoisonedCollection hooks(*run.store, 4);
    ::testing::internal::CaptureStderr();
    auto st = driver.Run(hooks);
    const std::string err = ::testing::internal::GetCapturedStderr();
    ASSERT_TRUE(st.ok()) << st.ToString();
    EXPECT_NE(err.find("training leaves out record 0: "), std::string::npos) << err;  // named
    EXPECT_NE(err.find("0 steps"), std::string::npos) << err;
  }
  auto log = TrainLog(dir);
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0]["skipped_records"], 1);  // counted
  EXPECT_EQ(log[0]["trained_records"], 5);
  // A resume, one iteration more, over the same store: it goes on.
  cfg.iterations = 2;
  auto again = std::move(OpenRun(cfg, dir, true, false)).value();
  DaggerDriver resumed(cfg, *again.dir, *again.store, *again.policy, *again.checkpointer, again.state);
  FakeCollection more(*again.store, 4);
  ASSERT_TRUE(resumed.Run(more).ok());
  log = TrainLog(dir);
  ASSERT_EQ(log.size(), 2u);
  EXPECT_EQ(log[1]["skipped_records"], 1);
  EXPECT_EQ(log[1]["dataset"], 9);
  EXPECT_TRUE(std::isfinite(log[1]["loss"].get<double>()));
}

TEST(DaggerDriver, RetriesACheckpointThatCannotBeWritten) {
  core::ArmFailPoint("checkpoint.save", 2);  // the first two writes fail
  auto cfg = Config();
  cfg.iterations = 1;
  const std::string dir = RunDirPath("retry");
  auto run = std::move(OpenRun(cfg, dir, false, false)).value();
  DaggerDriver driver(cfg, *run.dir, *run.store, *run.policy, *run.checkpointer, run.state);
  FakeCollection hooks(*run.store, 4);
  ASSERT_TRUE(driver.Run(hooks).ok());
  core::ArmFailPoint("", 0);
  EXPECT_EQ(hooks.published, (std::vector<uint64_t>{1}));
  EXPECT_TRUE(fs::exists(dir + "/checkpoints/ckpt-000001.law"));
  const auto log = TrainLog(dir);
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0]["checkpoint_attempts"], 3);
  EXPECT_GE(log[0]["checkpoint_seconds"].get<double>(), 0.1);  // two waits of retry_seconds
}

TEST(DaggerDriver, WeightsThatAreNotFiniteAreNeverCheckpointedOrPublished) {
  // Every step's loss and gradient are finite, and yet an infinite learning
  // rate (which a config file cannot give; set in the driver's config here)
  // turns the weights into infinities and NaN at the first update. The driver
  // must keep the weights from before the iteration.
  auto cfg = Config();
  cfg.iterations = 1;
  const std::string dir = RunDirPath("poison");
  auto run = std::move(OpenRun(cfg, dir, false, false)).value();
  const std::string before = run.policy->ExportWeights();
  cfg.lr = INFINITY;
  DaggerDriver driver(cfg, *run.dir, *run.store, *run.policy, *run.checkpointer, run.state);
  FakeCollection hooks(*run.store, 4);
  auto st = driver.Run(hooks);
  ASSERT_TRUE(st.ok()) << st.ToString();
  EXPECT_TRUE(run.policy->CheckFinite().ok());
  EXPECT_TRUE(run.policy->ExportWeights() == before);
  ASSERT_EQ(hooks.published.size(), 1u);  // the iteration is done, with the previous weights
  auto ckpt = store::LoadCheckpoint(dir + "/checkpoints/ckpt-000001.law");
  ASSERT_TRUE(ckpt.ok()) << ckpt.status().ToString();
  EXPECT_TRUE(ckpt->model == before);
  const auto log = TrainLog(dir);
  ASSERT_EQ(log.size(), 1u);
  EXPECT_EQ(log[0]["weights_restored"], true);
  // After the poisoned first step every later loss is NaN: those updates were skipped.
  EXPECT_GE(log[0]["skipped_updates"].get<int>(), 1);
}

}  // namespace
}  // namespace law::learner
