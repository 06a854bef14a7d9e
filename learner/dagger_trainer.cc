#include "learner/dagger_trainer.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>

#include "actor/collector.h"
#include "common/core/log.h"
#include "common/core/progress.h"
#include "common/image/plot.h"
#include "common/store/checkpoint.h"
#include "common/store/trajectory_store.h"

namespace law::learner {

using core::Result;
using core::Status;
namespace fs = std::filesystem;

namespace {

double Seconds(std::chrono::steady_clock::time_point since) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - since).count();
}

}  // namespace

Result<RunSummary> RunDagger(const TrainConfig& cfg, const RunOptions& opt) {
  auto log = core::Logger("learner");
  std::error_code ec;
  fs::create_directories(opt.run_dir, ec);
  if (ec) return Status::IoError("cannot create run dir '{}': {}", opt.run_dir, ec.message());
  const std::string ckpt_dir = (fs::path(opt.run_dir) / "checkpoints").string();
  const std::string store_path = (fs::path(opt.run_dir) / "trajectories.log").string();

  // Data.
  LAW_ASSIGN_OR_RETURN(episodes::Dataset split, episodes::LoadDataset(episodes::SplitPath(cfg.dataset_dir, cfg.split)));
  episodes::GroundTruthMap gt;
  if (auto g = episodes::LoadGroundTruth(episodes::GroundTruthPath(cfg.dataset_dir, cfg.split)); g.ok()) gt = std::move(g).value();
  eval::WorldCache worlds(cfg.scenes_dir.empty() ? cfg.dataset_dir + "/scenes" : cfg.scenes_dir);
  for (const auto& e : split.episodes) {
    auto w = worlds.Get(e.scene_id);
    if (!w.ok()) return w.status().WithContext("episode " + e.episode_id);
  }

  // Policy and durable state.
  LAW_ASSIGN_OR_RETURN(auto policy, policy::Policy::Create(cfg.policy, cfg.seed));
  policy->SetLearningRate(cfg.lr);
  uint64_t dropped = 0;
  LAW_ASSIGN_OR_RETURN(store::TrajectoryStore traj, store::TrajectoryStore::Open(store_path, &dropped));
  store::Checkpoint state;
  state.seed = cfg.seed;
  state.policy_config_json = cfg.policy.ToJson();
  std::vector<std::string> skipped;
  auto latest = store::LoadLatestCheckpoint(ckpt_dir, &skipped);
  for (const auto& s : skipped) log->warn("skipping damaged checkpoint: {}", s);
  if (!opt.resume && (latest.ok() || traj.size() > 0))
    return Status::InvalidArgument("run dir '{}' already holds a run ({} trajectories{}): pass --resume, or use a new --run-dir",
                                   opt.run_dir, traj.size(), latest.ok() ? fmt::format(", checkpoint {}", latest->iteration) : "");
  if (opt.resume && latest.ok()) {
    state = std::move(latest).value();
    LAW_RETURN_IF_ERROR(policy->ImportWeights(state.model).WithContext("resume"));
    LAW_RETURN_IF_ERROR(policy->ImportOptimizer(state.optimizer).WithContext("resume"));
    policy->SetLearningRate(cfg.lr);
    if (traj.size() < state.dataset_episodes)
      return Status::Corruption("{}: holds {} trajectories but checkpoint {} recorded {}", store_path, traj.size(),
                                state.iteration, state.dataset_episodes);
    log->info("resuming after iteration {}: {} trajectories ({} since the checkpoint)", state.iteration, traj.size(),
              traj.size() - state.dataset_episodes);
  } else if (opt.resume) {
    log->info("no checkpoint in {}: starting at iteration 0 with the {} stored trajectories", ckpt_dir, traj.size());
  }
  {
    std::ofstream(fs::path(opt.run_dir) / "config.yaml") << cfg.ToYaml();
  }
  std::ofstream jsonl(fs::path(opt.run_dir) / "train_log.jsonl", std::ios::app);

  actor::CollectorOptions copt;
  copt.envs = cfg.envs;
  copt.threads = cfg.threads;
  copt.max_steps = cfg.max_steps;
  copt.depth_size = cfg.policy.depth_size;
  copt.rgb_size = cfg.policy.rgb_size;
  copt.run_id = cfg.seed;
  actor::Collector collector(split, gt.empty() ? nullptr : &gt, worlds, policy.get(), copt);
  const policy::LossParams loss_params{cfg.inflection_coef, cfg.progress_alpha};

  std::vector<double> accuracy_history(state.iteration_loss.size(), NAN);  // not kept across a resume
  RunSummary summary;
  summary.start_iteration = static_cast<int>(state.iteration);
  for (int it = static_cast<int>(state.iteration); it < cfg.iterations; ++it) {
    IterationReport rep;
    rep.iteration = it;
    rep.beta = cfg.BetaAt(it);
    rep.supervision = cfg.SupervisionAt(it);
    LAW_ASSIGN_OR_RETURN(auto sup, actor::ParseSupervision(rep.supervision));
    // Collect what this iteration still needs.
    auto t0 = std::chrono::steady_clock::now();
    const size_t before = state.dataset_episodes;
    const int need = cfg.update_size - static_cast<int>(traj.size() - before);
    int successes = 0;
    if (need > 0) {
      core::Rng rng(cfg.seed * 1000003ULL + static_cast<uint64_t>(it) * 7919ULL + traj.size());
      LAW_RETURN_IF_ERROR(collector.Collect(need, rep.beta, sup, it, state.policy_version, traj.size(), rng,
                                            [&](store::TrajectoryRecord&& r) {
                                              successes += r.success;
                                              state.collected_steps += r.steps.size();
                                              return traj.Append(store::EncodeTrajectory(r));
                                            }));
      rep.collected = need;
      rep.collected_success = static_cast<double>(successes) / need;
    }
    rep.dataset = traj.size();
    rep.collect_seconds = Seconds(t0);
    // Train over the aggregate.
    auto t1 = std::chrono::steady_clock::now();
    core::Rng shuffle(cfg.seed * 31ULL + static_cast<uint64_t>(it));
    const size_t n = traj.size();
    const uint64_t batches_per_epoch = (n + cfg.batch_size - 1) / cfg.batch_size;
    core::Progress progress(fmt::format("train it {}", it), batches_per_epoch * cfg.epochs, "batches");
    double loss_sum = 0, acc_sum = 0;
    int batches = 0;
    for (int epoch = 0; epoch < cfg.epochs; ++epoch) {
      std::vector<size_t> order(n);
      for (size_t i = 0; i < n; ++i) order[i] = i;
      for (size_t i = n; i > 1; --i) std::swap(order[i - 1], order[shuffle.UniformInt(0, static_cast<int64_t>(i) - 1)]);
      for (size_t b = 0; b < n; b += cfg.batch_size) {
        std::vector<policy::EpisodeData> data;
        for (size_t k = b; k < std::min(n, b + cfg.batch_size); ++k) {
          LAW_ASSIGN_OR_RETURN(std::string bytes, traj.Read(order[k]));
          LAW_ASSIGN_OR_RETURN(auto rec, store::DecodeTrajectory(bytes, store_path));
          data.push_back(store::ToEpisodeData(rec));
        }
        std::vector<const policy::EpisodeData*> ptrs;
        for (const auto& d : data) ptrs.push_back(&d);
        LAW_ASSIGN_OR_RETURN(auto st, policy->TrainStep(ptrs, loss_params));
        loss_sum += st.loss;
        acc_sum += st.accuracy;
        ++batches;
        ++state.train_updates;
        progress.Add();
      }
    }
    progress.Finish();
    rep.loss = batches ? loss_sum / batches : 0;
    rep.accuracy = batches ? acc_sum / batches : 0;
    rep.train_seconds = Seconds(t1);
    // Checkpoint.
    state.iteration = static_cast<uint64_t>(it + 1);
    state.beta = rep.beta;
    state.dataset_episodes = traj.size();
    state.store_bytes = traj.bytes();
    state.policy_version += 1;
    state.policy_config_json = cfg.policy.ToJson();
    state.train_config_yaml = cfg.ToYaml();
    state.iteration_loss.push_back(rep.loss);
    state.model = policy->ExportWeights();
    state.optimizer = policy->ExportOptimizer();
    LAW_RETURN_IF_ERROR(store::SaveCheckpoint(ckpt_dir, state, cfg.keep_checkpoints));
    jsonl << nlohmann::json{{"iteration", it},          {"beta", rep.beta},
                            {"supervision", rep.supervision}, {"collected", rep.collected},
                            {"dataset", rep.dataset},   {"collected_success", rep.collected_success},
                            {"loss", rep.loss},         {"accuracy", rep.accuracy},
                            {"collect_seconds", rep.collect_seconds}, {"train_seconds", rep.train_seconds}}
                 .dump()
          << std::endl;
    std::fprintf(stderr, "iteration %d: beta %.3f, %s, %zu episodes, loss %.4f, accuracy %.3f (collect %.1f s, train %.1f s)\n",
                 it, rep.beta, rep.supervision.c_str(), rep.dataset, rep.loss, rep.accuracy, rep.collect_seconds,
                 rep.train_seconds);
    accuracy_history.push_back(rep.accuracy);
    if (auto st = image::PlotLines((fs::path(opt.run_dir) / "training.png").string(), "DAgger training (" + opt.run_dir + ")",
                                   "iteration", {{"loss", state.iteration_loss, {220, 60, 40}}, {"accuracy", accuracy_history, {40, 80, 230}}});
        !st.ok())
      log->warn("training plot not written: {}", st.ToString());
    if (opt.on_iteration) opt.on_iteration(rep);
  }
  summary.iterations_done = static_cast<int>(state.iteration);
  summary.dataset = traj.size();
  return summary;
}

}  // namespace law::learner
