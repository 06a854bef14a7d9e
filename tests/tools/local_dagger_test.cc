// `law train`'s composition (tools/local_dagger.cc): DAgger in one process.
#include "tools/local_dagger.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>

#include "actor/policy_eval.h"
#include "common/core/process.h"
#include "common/datagen/generator.h"
#include "common/store/checkpoint.h"
#include "common/store/trajectory_store.h"
#include "learner/prefetch.h"
#include "learner/trainer.h"
#include "tests/testing/datasets.h"
#include "tests/testing/fixtures.h"

namespace law::tools {
namespace {

namespace fs = std::filesystem;

class TrainingProcess : public ::testing::Environment {
 public:
  void SetUp() override { core::TuneProcessForPolicy(); }
};
const auto* const kTrainingProcess = ::testing::AddGlobalTestEnvironment(new TrainingProcess);

// A short DAgger run must beat a forward-only and a random agent on SR.
TEST(Dagger, ShortRunBeatsForwardOnlyAndRandomAgents) {
  const std::string dir = (fs::temp_directory_path() / ("law_learn_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  // 60 val_seen episodes: one success is 0.017 SR.
  const datagen::DatasetOptions d = testing::SmallDataset(dir + "/data", 3, 30, 20, 11);
  ASSERT_TRUE(datagen::GenerateDataset(d).ok());

  auto cfg = config::TrainConfig::FromYaml(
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
  // Appended in draw order (seq), whichever order the collector's threads finished
  // them in, so that a seed trains on the same batches every time.
  std::vector<store::TrajectoryKey> keys;
  ASSERT_TRUE(store::TrajectoryStore::OpenReadOnly(opt.run_dir + "/trajectories.log", &keys).ok());
  ASSERT_EQ(keys.size(), 180u);
  for (size_t i = 0; i < keys.size(); ++i) EXPECT_EQ(keys[i].seq, i) << "record " << i;

  auto ckpt = store::LoadLatestCheckpoint(opt.run_dir + "/checkpoints");
  ASSERT_TRUE(ckpt.ok());
  auto val = std::move(eval::OpenSplit(d.out_dir, "val_seen")).value();
  eval::EvalOptions eo;
  eo.progress = false;
  eo.threads = 2;
  auto policy = std::move(policy::Policy::Create(cfg->policy, 0)).value();
  ASSERT_TRUE(policy->ImportWeights(ckpt->model).ok());
  actor::PolicyEvalOptions po;
  po.progress = false;
  po.max_steps = eo.max_steps;
  auto trained = eval::Summarize(*actor::EvaluatePolicy(val, *policy, po));
  auto forward = eval::Summarize(*eval::RunSplit(
      val,
      [](const sim::World&, const episodes::Episode&, const episodes::GroundTruth*) -> core::Result<eval::AgentFn> {
        return eval::AgentFn(
            [](const sim::Simulator&) -> core::Result<sim::Action> { return sim::Action::kMoveForward; });
      },
      eo));
  auto random = eval::Summarize(*eval::RunSplit(
      val,
      [](const sim::World&, const episodes::Episode& ep, const episodes::GroundTruth*) -> core::Result<eval::AgentFn> {
        auto rng = std::make_shared<core::Rng>(std::hash<std::string>()(ep.episode_id));
        return eval::AgentFn([rng](const sim::Simulator&) -> core::Result<sim::Action> {
          return static_cast<sim::Action>(rng->UniformInt(0, agent::kNumActions - 1));
        });
      },
      eo));
  std::printf("val_seen SR: trained %.3f, forward-only %.3f, random %.3f; nDTW trained %.3f forward %.3f random %.3f\n",
              trained.means.success, forward.means.success, random.means.success, trained.means.ndtw,
              forward.means.ndtw, random.means.ndtw);
  EXPECT_GE(trained.means.success, forward.means.success + 0.1);
  EXPECT_GE(trained.means.success, random.means.success + 0.1);
  EXPECT_GT(trained.means.ndtw, forward.means.ndtw);

  // The run's recorded episodes (the oracle's and the policy's, of every
  // iteration) train step for step alike on the fused kernels and on the eager
  // modules (the reference), from the same weights: loss, accuracy and gradient
  // norm of every step, and the loss of the weights they end with.
  auto st = std::move(store::TrajectoryStore::OpenReadOnly(opt.run_dir + "/trajectories.log")).value();
  std::vector<policy::EpisodeData> recorded;
  for (size_t i = 0; i < st.size() && recorded.size() < 40; i += 4) {
    auto e = learner::LoadEpisode(st, i, learner::TrainingContract(*cfg));
    ASSERT_TRUE(e.ok() && e->has_value()) << i;
    recorded.push_back(std::move(**e));
  }
  std::unique_ptr<policy::Policy> kernels[2];
  for (int k = 0; k < 2; ++k) {
    kernels[k] = std::move(policy::Policy::Create(cfg->policy, 3)).value();
    kernels[k]->SetTrainKernels(k == 0 ? policy::TrainKernels::kFused : policy::TrainKernels::kEager);
    kernels[k]->SetLearningRate(cfg->lr);
  }
  const policy::LossParams lp{cfg->inflection_coef, cfg->progress_alpha, cfg->stop_weight};
  std::vector<const policy::EpisodeData*> all;
  for (const auto& e : recorded) all.push_back(&e);
  int padded = 0;
  for (size_t b = 0; b + 5 <= recorded.size(); b += 5) {
    const std::vector<const policy::EpisodeData*> batch(all.begin() + b, all.begin() + b + 5);
    auto fused = kernels[0]->TrainStep(batch, lp), eager = kernels[1]->TrainStep(batch, lp);
    ASSERT_TRUE(fused.ok() && eager.ok());
    EXPECT_NEAR(fused->loss, eager->loss, 1e-4 * std::max(1.0, eager->loss)) << "batch " << b / 5;
    EXPECT_NEAR(fused->accuracy, eager->accuracy, 1e-9) << "batch " << b / 5;
    EXPECT_NEAR(fused->grad_norm, eager->grad_norm, 1e-3 * eager->grad_norm) << "batch " << b / 5;
    EXPECT_EQ(fused->steps, eager->steps);
    EXPECT_EQ(fused->computed_steps, fused->steps);  // no padding computed
    padded += eager->computed_steps - eager->steps;
  }
  EXPECT_GT(padded, 0);  // the eager path computes padding
  auto fused_end = kernels[0]->Evaluate(all, lp), eager_end = kernels[1]->Evaluate(all, lp);
  ASSERT_TRUE(fused_end.ok() && eager_end.ok());
  EXPECT_NEAR(fused_end->loss, eager_end->loss, 1e-4 * std::max(1.0, eager_end->loss));
  fs::remove_all(dir);
}

// `law train` opens its run as law-learner does (learner::OpenRun): the store's
// direct I/O and the policy's device come from the config's service section.
TEST(Dagger, TheRunOpensWithTheServiceDeviceAndStoreSettings) {
  const std::string dir = (fs::temp_directory_path() / ("law_open_" + std::to_string(::getpid()))).string();
  fs::remove_all(dir);
  const datagen::DatasetOptions d = testing::SmallDataset(dir + "/data", 1, 4, 0, 12);
  ASSERT_TRUE(datagen::GenerateDataset(d).ok());
  auto config = [&](const std::string& device, bool direct) {
    return *config::TrainConfig::FromYaml(
        "policy: {hidden: 16, text_hidden: 8, depth_size: 16, rgb_size: 16, depth_channels: 4, rgb_channels: 4,"
        " spatial_embed: 4, depth_out: 4, rgb_out: 4}\n"
        "dagger: {iterations: 1, update_size: 2, epochs: 1, batch_size: 2}\n"
        "collect: {envs: 2, max_steps: 40}\n",
        {"dataset.dir=" + d.out_dir, "service.device=" + device,
         std::string("service.store_direct_io=") + (direct ? "true" : "false")});
  };
  // What direct I/O this file system gives a store that asks for it.
  bool fs_direct = false;
  {
    auto probe = store::TrajectoryStore::Open(dir + "/probe.log", nullptr, true);
    ASSERT_TRUE(probe.ok());
    fs_direct = probe->direct_io();
  }
  for (bool direct : {false, true}) {
    LocalRunOptions opt;
    opt.run_dir = dir + (direct ? "/direct" : "/buffered");
    auto run = RunLocalDagger(config("cpu", direct), opt);
    ASSERT_TRUE(run.ok()) << run.status().ToString();
    EXPECT_EQ(run->iterations_done, 1);
    EXPECT_EQ(run->direct_io, direct && fs_direct) << "store_direct_io " << direct;
  }
  // A device this LibTorch or machine does not have is refused by name, before anything is collected.
  LocalRunOptions opt;
  opt.run_dir = dir + "/cuda";
  auto cuda = RunLocalDagger(config("cuda", true), opt);
  if (cuda.ok()) GTEST_SKIP() << "a GPU is visible: the CUDA path is PolicyDevice.CudaTrainsAndItsBytesLoadOnTheCpu's";
  EXPECT_EQ(cuda.status().code(), core::StatusCode::kUnavailable) << cuda.status().ToString();
  EXPECT_NE(cuda.status().message().find("device 'cuda'"), std::string::npos) << cuda.status().ToString();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace law::tools
