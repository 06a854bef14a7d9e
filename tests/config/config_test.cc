#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "common/config/train_config.h"

namespace law::config {
namespace {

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

TEST(TrainConfig, ModeIsAnEnumParsedOnce) {
  EXPECT_EQ(TrainConfig().mode, ServiceMode::kSync);
  auto a = TrainConfig::FromYaml("service: {mode: async}\n");
  ASSERT_TRUE(a.ok()) << a.status().ToString();
  EXPECT_EQ(a->mode, ServiceMode::kAsync);
  EXPECT_EQ(TrainConfig::FromYaml(a->ToYaml())->mode, ServiceMode::kAsync);  // written back as "async"
  auto bad = TrainConfig::FromYaml("", {"service.mode=later"});
  EXPECT_NE(bad.status().message().find("'later' is not sync or async"), std::string::npos) << bad.status().ToString();
}

TEST(TrainConfig, TrainingSafetyKeys) {
  auto c = TrainConfig::FromYaml("dagger: {grad_clip: 5}\ncheckpoints: {retry_seconds: 2}\n");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_DOUBLE_EQ(c->grad_clip, 5);
  EXPECT_DOUBLE_EQ(c->checkpoint_retry_seconds, 2);
  EXPECT_NE(TrainConfig::FromYaml("dagger: {grad_clip: -1}\n").status().message().find("grad_clip >= 0"),
            std::string::npos);
  EXPECT_NE(TrainConfig::FromYaml("dagger: {grad_clip: .inf}\n").status().message().find("grad_clip"),
            std::string::npos);
  // A learning rate LibTorch cannot even represent as a float is refused here, not at the first step.
  EXPECT_NE(TrainConfig::FromYaml("dagger: {lr: 1.0e39}\n").status().message().find("0 < lr <= 1"), std::string::npos);
}

TEST(TrainConfig, StopRadiusIsBetweenAStepAndTheSuccessDistance) {
  EXPECT_FLOAT_EQ(TrainConfig().stop_radius, 0.5f);
  auto c = TrainConfig::FromYaml("dagger: {stop_radius: 1.5}\n");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_FLOAT_EQ(c->stop_radius, 1.5f);
  EXPECT_NE(c->ToYaml().find("stop_radius: 1.5"), std::string::npos) << c->ToYaml();
  for (const char* bad : {"0.1", "3", "-1", ".nan"}) {
    auto r = TrainConfig::FromYaml(std::string("dagger: {stop_radius: ") + bad + "}\n");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.status().message().find("dagger.stop_radius"), std::string::npos) << r.status().ToString();
  }
}

TEST(TrainConfig, LawLookaheadIsBetweenAStepAndTheSuccessDistance) {
  EXPECT_FLOAT_EQ(TrainConfig().law_lookahead, 0.5f);
  auto c = TrainConfig::FromYaml("dagger: {law_lookahead: 1.0}\n");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_FLOAT_EQ(c->law_lookahead, 1.0f);
  EXPECT_NE(c->ToYaml().find("law_lookahead: 1"), std::string::npos) << c->ToYaml();
  for (const char* bad : {"0.1", "3", "-1", ".nan"}) {
    auto r = TrainConfig::FromYaml(std::string("dagger: {law_lookahead: ") + bad + "}\n");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.status().message().find("dagger.law_lookahead"), std::string::npos) << r.status().ToString();
  }
}

TEST(TrainConfig, SampleActionsIsABoolean) {
  EXPECT_TRUE(TrainConfig().sample_actions);  // VLN-CE samples
  auto c = TrainConfig::FromYaml("dagger: {sample_actions: false}\n");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_FALSE(c->sample_actions);
  EXPECT_NE(c->ToYaml().find("sample_actions: false"), std::string::npos) << c->ToYaml();
  auto bad = TrainConfig::FromYaml("dagger: {sample_actions: often}\n");
  ASSERT_FALSE(bad.ok());
  EXPECT_NE(bad.status().message().find("sample_actions"), std::string::npos) << bad.status().ToString();
}

TEST(TrainConfig, StopWeightIsAPositiveFiniteWeight) {
  EXPECT_FLOAT_EQ(TrainConfig().stop_weight, 1.0f);
  auto c = TrainConfig::FromYaml("dagger: {stop_weight: 4}\n");
  ASSERT_TRUE(c.ok()) << c.status().ToString();
  EXPECT_FLOAT_EQ(c->stop_weight, 4.0f);
  EXPECT_NE(c->ToYaml().find("stop_weight: 4"), std::string::npos) << c->ToYaml();
  for (const char* bad : {"0", "-2", ".nan", ".inf"}) {
    auto r = TrainConfig::FromYaml(std::string("dagger: {stop_weight: ") + bad + "}\n");
    ASSERT_FALSE(r.ok()) << bad;
    EXPECT_NE(r.status().message().find("dagger.stop_weight"), std::string::npos) << r.status().ToString();
  }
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
  EXPECT_EQ(json.size(), 20u);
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

}  // namespace
}  // namespace law::config
