#include <gtest/gtest.h>

#include <unistd.h>

#include <filesystem>

#include "learner/run_dir.h"
#include "learner/schedule.h"
#include "learner/train_config.h"

namespace law::learner {
namespace {

namespace fs = std::filesystem;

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
  EXPECT_FALSE(TrainConfig::FromYaml("dagger:\n  p: 1.5\n").ok());
  EXPECT_FALSE(TrainConfig::FromYaml("seed: 1", {"nokey"}).ok());
  EXPECT_FALSE(TrainConfig::FromYaml("[1, 2").ok());
}

TEST(DaggerSchedule, SupervisionSwitchesAndCompletion) {
  auto c = *TrainConfig::FromYaml("dagger:\n  supervision: goal->goal+law-pano\n  switch_iteration: 2\n  update_size: 7\n  iterations: 3\n");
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
