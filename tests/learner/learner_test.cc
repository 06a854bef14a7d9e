#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "learner/batch.h"
#include "learner/run_dir.h"
#include "learner/schedule.h"
#include "learner/train_config.h"

namespace law::learner {
namespace {

namespace fs = std::filesystem;

TEST(TrainConfig, YamlOverridesAndStrictKeys) {
  auto c = TrainConfig::FromYaml("seed: 4\ndagger:\n  iterations: 3\n  p: 0.5\npolicy:\n  hidden: 64\n",
                                 {"dagger.epochs=2", "collect.envs=2"});
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_EQ(c->seed, 4u);
  EXPECT_EQ(c->iterations, 3);
  EXPECT_EQ(c->epochs, 2);
  EXPECT_EQ(c->envs, 2);
  EXPECT_EQ(c->policy.hidden, 64);
  EXPECT_EQ(c->update_size, 5000);  // VLN-CE default kept
  EXPECT_DOUBLE_EQ(c->lr, 2.5e-4);
  DaggerSchedule schedule(*c);
  EXPECT_DOUBLE_EQ(schedule.Beta(0), 1.0);
  EXPECT_DOUBLE_EQ(schedule.Beta(3), 0.125);
  auto again = TrainConfig::FromYaml(c->ToYaml());
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->ToYaml(), c->ToYaml());
  auto unknown = TrainConfig::FromYaml("dagger:\n  iteratons: 3\n");
  EXPECT_NE(unknown.status().message().find("'dagger.iteratons'"), std::string::npos) << unknown.status().ToString();
  auto bad = TrainConfig::FromYaml("dagger:\n  iterations: many\n");
  EXPECT_NE(bad.status().message().find("dagger.iterations"), std::string::npos) << bad.status().ToString();
  auto p_high = TrainConfig::FromYaml("dagger:\n  p: 1.5\n");
  EXPECT_NE(p_high.status().message().find("0 < p <= 1"), std::string::npos) << p_high.status().ToString();
  EXPECT_NE(p_high.status().message().find("p 1.5"), std::string::npos) << p_high.status().ToString();
  auto huge = TrainConfig::FromYaml("collect:\n  envs: 100000\n");
  EXPECT_NE(huge.status().message().find("collect.envs 100000 is more than 4096"), std::string::npos)
      << huge.status().ToString();
  auto nan_lr = TrainConfig::FromYaml("dagger:\n  lr: .nan\n");
  EXPECT_NE(nan_lr.status().message().find("lr nan"), std::string::npos) << nan_lr.status().ToString();
  EXPECT_FALSE(TrainConfig::FromYaml("seed: 1", {"nokey"}).ok());
  auto syntax = TrainConfig::FromYaml("[1, 2");
  EXPECT_EQ(syntax.status().code(), core::StatusCode::kInvalidArgument);
  EXPECT_NE(syntax.status().message().find("training config: not valid YAML"), std::string::npos)
      << syntax.status().ToString();
  // yaml-cpp throws on these; they come back as one InvalidArgument each.
  auto bad_set = TrainConfig::FromYaml("", {"dagger.iterations=[1"});
  EXPECT_EQ(bad_set.status().code(), core::StatusCode::kInvalidArgument);
  EXPECT_NE(bad_set.status().message().find("override 'dagger.iterations=[1'"), std::string::npos)
      << bad_set.status().ToString();
  EXPECT_EQ(TrainConfig::FromYaml("[a, b]: 1\n").status().code(), core::StatusCode::kInvalidArgument);
}

TEST(TrainConfig, ServiceDeviceIsRead) {
  EXPECT_EQ(TrainConfig().device, "cpu");
  auto from_yaml = TrainConfig::FromYaml("service:\n  device: cuda:1\n");
  ASSERT_TRUE(from_yaml.ok()) << from_yaml.status().ToString();
  EXPECT_EQ(from_yaml->device, "cuda:1");
  auto overridden = TrainConfig::FromYaml("service:\n  device: cuda:1\n", {"service.device=cuda"});
  ASSERT_TRUE(overridden.ok()) << overridden.status().ToString();
  EXPECT_EQ(overridden->device, "cuda");
  auto again = TrainConfig::FromYaml(overridden->ToYaml());
  ASSERT_TRUE(again.ok()) << again.status().ToString();
  EXPECT_EQ(again->device, "cuda");
  // The value is checked where the policy is built (Policy::Create), not here.
  EXPECT_EQ(TrainConfig::FromYaml("", {"service.device=tpu"})->device, "tpu");
}

TEST(TrainConfig, PolicyKeysComeFromThePolicyConfigFieldList) {
  // Every PolicyConfig field is a policy.* key, with the same name as in its JSON.
  TrainConfig c;
  std::string yaml = c.ToYaml();
  auto json = nlohmann::json::parse(c.policy.ToJson());
  EXPECT_EQ(json.size(), 17u);
  for (auto it = json.begin(); it != json.end(); ++it) {
    auto set = TrainConfig::FromYaml(
        "", {"policy." + it.key() + "=" +
             (it.value().is_string() ? "'" + it.value().get<std::string>() + "'" : it.value().dump())});
    EXPECT_TRUE(set.ok()) << it.key() << ": " << set.status().ToString();
  }
  auto changed = TrainConfig::FromYaml("policy: {hidden: 40, glove: /g.json.gz}\n");
  ASSERT_TRUE(changed.ok());
  auto back = policy::PolicyConfig::FromJson(changed->policy.ToJson());
  ASSERT_TRUE(back.ok()) << back.status().ToString();
  EXPECT_EQ(back->hidden, 40);
  EXPECT_EQ(back->glove_path, "/g.json.gz");
}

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
  auto c = *TrainConfig::FromYaml(
      "dagger:\n  supervision: goal->goal+law-pano\n  switch_iteration: 2\n  update_size: 7\n  iterations: 3\n");
  DaggerSchedule s(c);
  EXPECT_EQ(s.Supervision(0), "goal");
  EXPECT_EQ(s.Supervision(1), "goal");
  EXPECT_EQ(s.Supervision(2), "goal+law-pano");
  EXPECT_FALSE(s.CollectionComplete(6));
  EXPECT_TRUE(s.CollectionComplete(7));
  EXPECT_FALSE(s.Finished(2));
  EXPECT_TRUE(s.Finished(3));
}

}  // namespace
}  // namespace law::learner
