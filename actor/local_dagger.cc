#include "actor/local_dagger.h"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <nlohmann/json.hpp>
#include <set>

#include "actor/collector.h"
#include "common/core/clock.h"
#include "common/core/crash_point.h"
#include "common/core/log.h"
#include "common/core/progress.h"
#include "common/store/trajectory_store.h"
#include "learner/checkpointer.h"
#include "learner/run_dir.h"
#include "learner/schedule.h"
#include "learner/trainer.h"

namespace law::actor {

using core::Result;
using core::Status;

Result<RunSummary> RunLocalDagger(const learner::TrainConfig& cfg, const LocalRunOptions& opt) {
  auto log = core::Logger("learner");
  LAW_ASSIGN_OR_RETURN(learner::RunDir rd, learner::RunDir::Open(opt.run_dir, opt.resume));
  LAW_ASSIGN_OR_RETURN(eval::SplitWorlds split, eval::OpenSplit(cfg.dataset_dir, cfg.split, cfg.scenes_dir));

  // Durable state: the store (indexing which draws of which iteration it holds)
  // and the newest valid checkpoint.
  std::vector<store::TrajectoryKey> keys;
  LAW_ASSIGN_OR_RETURN(store::TrajectoryStore traj, store::TrajectoryStore::Open(rd.store_path(), &keys));
  std::map<int, std::set<uint64_t>> stored_draws;  // this run's draws (seqs), per iteration
  for (const auto& k : keys)
    if (k.run_id == rd.run_id()) stored_draws[k.dagger_iteration].insert(k.seq);
  LAW_ASSIGN_OR_RETURN(auto policy, policy::Policy::Create(cfg.policy, core::DeriveSeed(cfg.seed, "policy-init")));
  learner::Checkpointer checkpointer(rd.checkpoints_dir(), cfg.keep_checkpoints);
  LAW_ASSIGN_OR_RETURN(store::Checkpoint state,
                       learner::StartState(checkpointer, rd.run_id(), cfg.seed, opt.resume, *policy, traj));
  if (auto st = learner::CompleteTrainLog(rd, state); !st.ok()) core::Logger("train")->warn("{}", st.ToString());
  LAW_RETURN_IF_ERROR(rd.WriteConfig(cfg.ToYaml()));

  CollectorOptions copt;
  copt.envs = cfg.envs;
  copt.threads = cfg.threads;
  copt.max_steps = cfg.max_steps;
  copt.seed = cfg.seed;
  copt.run_id = rd.run_id();
  Collector collector(split, policy.get(), cfg.policy.depth_size, cfg.policy.rgb_size, copt);
  learner::DaggerSchedule schedule(cfg);
  learner::Trainer trainer(*policy, cfg);

  std::vector<double> accuracy_history(state.iteration_loss.size(), NAN);  // not kept across a resume
  RunSummary summary;
  summary.start_iteration = static_cast<int>(state.iteration);
  for (int it = static_cast<int>(state.iteration); !schedule.Finished(it); ++it) {
    IterationReport rep;
    rep.iteration = it;
    rep.beta = schedule.Beta(it);
    rep.supervision = schedule.Supervision(it);
    LAW_ASSIGN_OR_RETURN(auto sup, ParseSupervision(rep.supervision));
    // Collect the draws this iteration has not stored yet.
    auto t0 = std::chrono::steady_clock::now();
    const auto& done = stored_draws[it];
    if (!schedule.CollectionComplete(static_cast<int>(done.size()))) {
      const int need = schedule.update_size() - static_cast<int>(done.size());
      const uint64_t first_draw = static_cast<uint64_t>(it) * schedule.update_size();
      LAW_RETURN_IF_ERROR(
          collector.Begin({it, rep.beta, sup, state.policy_version, first_draw, schedule.update_size(), done}));
      core::Progress progress(fmt::format("collect it {}", it), static_cast<uint64_t>(need), "episodes");
      int successes = 0;
      std::vector<store::TrajectoryRecord> finished;
      while (!collector.idle()) {
        LAW_RETURN_IF_ERROR(collector.Step(&finished));
        for (auto& r : finished) {
          LAW_RETURN_IF_ERROR(traj.Append(store::EncodeTrajectory(r)));
          core::CrashPoint("collect.appended");
          successes += r.success;
          state.collected_steps += r.steps.size();
          progress.Add();
        }
        finished.clear();
      }
      progress.Finish();
      rep.collected = need;
      rep.collected_success = static_cast<double>(successes) / need;
    }
    rep.dataset = traj.size();
    rep.collect_seconds = core::SecondsSince(t0);
    // Train over the aggregate.
    auto t1 = std::chrono::steady_clock::now();
    LAW_ASSIGN_OR_RETURN(learner::TrainReport tr, trainer.TrainIteration(traj, it));
    rep.loss = tr.loss;
    rep.accuracy = tr.accuracy;
    rep.train_seconds = core::SecondsSince(t1);
    // Checkpoint.
    learner::RecordIteration(state, it, rep.beta, traj.size(), tr, traj, cfg, *policy);
    LAW_RETURN_IF_ERROR(checkpointer.Save(state));
    LAW_RETURN_IF_ERROR(rd.AppendLog(nlohmann::json{
        {"iteration", it},
        {"beta", rep.beta},
        {"supervision", rep.supervision},
        {"collected", rep.collected},
        {"dataset", rep.dataset},
        {"collected_success", rep.collected_success},
        {"loss", rep.loss},
        {"accuracy", rep.accuracy},
        {"collect_seconds", rep.collect_seconds},
        {"train_seconds",
         rep.train_seconds}}.dump()));
    std::fprintf(stderr,
                 "iteration %d: beta %.3f, %s, %zu episodes, loss %.4f, accuracy %.3f (collect %.1f s, train %.1f s)\n",
                 it, rep.beta, rep.supervision.c_str(), rep.dataset, rep.loss, rep.accuracy, rep.collect_seconds,
                 rep.train_seconds);
    accuracy_history.push_back(rep.accuracy);
    if (auto st = rd.PlotTraining(state.iteration_loss, accuracy_history); !st.ok())
      log->warn("training plot not written: {}", st.ToString());
    if (opt.on_iteration) opt.on_iteration(rep);
  }
  summary.iterations_done = static_cast<int>(state.iteration);
  summary.dataset = traj.size();
  return summary;
}

}  // namespace law::actor
