#include "tools/local_dagger.h"

#include <map>
#include <set>

#include "actor/collector.h"
#include "common/core/clock.h"
#include "common/core/crash_point.h"
#include "common/core/log.h"
#include "common/core/process.h"
#include "common/core/progress.h"
#include "common/store/trajectory_store.h"
#include "learner/checkpointer.h"
#include "learner/open_run.h"
#include "learner/run_dir.h"

namespace law::tools {

using core::Result;
using core::Status;

namespace {

// Collection in this process: the draws of an iteration that the store does
// not hold yet, appended in draw order. The collector's threads finish episodes
// in an order that depends on timing; the trainer shuffles by store index, so
// appending as they finish would make two runs of one seed train on different
// batches. A finished episode waits (in memory, not yet durable: a crash
// re-collects it, as any draw the store lacks) until every earlier draw of the
// iteration is appended.
class LocalCollection : public learner::IterationHooks {
 public:
  LocalCollection(actor::Collector& collector, store::TrajectoryStore& store,
                  std::map<int, std::set<uint64_t>> stored_draws,
                  std::function<void(const learner::IterationLog&)> on_iteration, const learner::DaggerDriver* driver)
      : collector_(collector),
        store_(store),
        stored_draws_(std::move(stored_draws)),
        on_iteration_(std::move(on_iteration)),
        driver_(driver) {}

  Result<learner::CollectReport> Collect(const learner::IterationStart& it, bool* stopped) override {
    learner::CollectReport rep;
    const auto t0 = core::SteadyClock::now();
    const auto& done = stored_draws_[it.iteration];
    const int need = it.episodes - static_cast<int>(done.size());
    if (need > 0) {
      LAW_ASSIGN_OR_RETURN(auto sup, actor::ParseSupervision(it.supervision));
      LAW_RETURN_IF_ERROR(
          collector_.Begin({it.iteration, it.beta, sup, it.policy_version, it.first_draw, it.episodes, done}));
      core::Progress progress(fmt::format("collect it {}", it.iteration), static_cast<uint64_t>(need), "episodes");
      std::vector<store::TrajectoryRecord> finished;
      std::map<uint64_t, store::TrajectoryRecord> waiting;  // by draw (seq)
      uint64_t next = it.first_draw;                        // the next draw to append
      auto skip_stored = [&] {
        while (done.count(next)) ++next;
      };
      skip_stored();
      while (!collector_.idle()) {
        if (core::StopRequested()) {
          *stopped = true;
          return rep;
        }
        LAW_RETURN_IF_ERROR(collector_.Step(&finished));
        for (auto& r : finished) waiting.emplace(r.seq, std::move(r));
        finished.clear();
        for (auto w = waiting.find(next); w != waiting.end(); w = waiting.find(next)) {
          const store::TrajectoryRecord& r = w->second;
          LAW_RETURN_IF_ERROR(store_.Append(store::EncodeTrajectory(r)));
          core::CrashPoint("collect.appended");
          ++rep.collected;
          rep.successes += r.success;
          rep.steps += r.steps.size();
          progress.Add();
          waiting.erase(w);
          ++next;
          skip_stored();
        }
      }
      if (!waiting.empty())
        return Status::Internal("collection of iteration {} ended with {} episodes waiting for draw {}", it.iteration,
                                waiting.size(), next);
      progress.Finish();
    }
    rep.collect_seconds = core::SecondsSince(t0);
    return rep;
  }

  Status Publish(const store::Checkpoint&) override {
    if (on_iteration_ && !driver_->iterations().empty()) on_iteration_(driver_->iterations().back());
    return Status::Ok();
  }

 private:
  actor::Collector& collector_;
  store::TrajectoryStore& store_;
  std::map<int, std::set<uint64_t>> stored_draws_;  // this run's draws (seqs), per iteration
  std::function<void(const learner::IterationLog&)> on_iteration_;
  const learner::DaggerDriver* driver_;
};

}  // namespace

Result<RunSummary> RunLocalDagger(const config::TrainConfig& cfg, const LocalRunOptions& opt) {
  // Where the run stands, as law-learner opens it (learner::OpenRun): the store
  // (indexing which draws of which iteration it holds, with direct I/O as
  // service.store_direct_io says), the policy on service.device, the newest valid
  // checkpoint.
  LAW_ASSIGN_OR_RETURN(learner::OpenedRun run,
                       learner::OpenRun(cfg, opt.run_dir, opt.resume, cfg.store_direct_io, cfg.device));
  LAW_ASSIGN_OR_RETURN(eval::SplitWorlds split, eval::OpenSplit(cfg.dataset_dir, cfg.split, cfg.scenes_dir));
  std::map<int, std::set<uint64_t>> stored_draws;
  for (const auto& k : run.keys)
    if (k.run_id == run.dir->run_id()) stored_draws[k.dagger_iteration].insert(k.seq);
  learner::RunDir& rd = *run.dir;
  store::TrajectoryStore& traj = *run.store;
  policy::Policy* policy = run.policy.get();
  learner::Checkpointer& checkpointer = *run.checkpointer;
  store::Checkpoint state = std::move(run.state);

  actor::CollectorOptions copt = actor::CollectorOptionsFrom(cfg);
  copt.run_id = rd.run_id();
  actor::Collector collector(split, policy, cfg.policy.depth_size, cfg.policy.rgb_size, copt);

  RunSummary summary;
  summary.start_iteration = static_cast<int>(state.iteration);
  learner::DaggerDriver driver(cfg, rd, traj, *policy, checkpointer, std::move(state));
  LocalCollection hooks(collector, traj, std::move(stored_draws), opt.on_iteration, &driver);
  LAW_RETURN_IF_ERROR(driver.Run(hooks));
  if (driver.stopped()) core::Logger("learner")->info("stopped by a signal; continue with --resume");
  summary.iterations_done = static_cast<int>(driver.state().iteration);
  summary.dataset = traj.size();
  summary.direct_io = traj.direct_io();
  return summary;
}

}  // namespace law::tools
