// law-learner's wiring: where the run starts (OpenRun), the DDS participant,
// the publisher and the ingest thread (IngestLoop), the metrics line, and the
// DaggerDriver's hooks: what collecting an iteration means over DDS (publish
// collect, wait for the episodes, pause and drain in sync mode) and what
// publishing its weights is. The rules live in the parts; this file says who
// calls them, on which thread.
#include "learner/service.h"

#include <filesystem>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/core/clock.h"
#include "common/core/mutex.h"
#include "common/core/process.h"
#include "common/core/rng.h"
#include "common/episodes/episode.h"
#include "common/monitor/exporter_process.h"
#include "common/monitor/metrics_log.h"
#include "learner/dagger_driver.h"
#include "learner/ingest_loop.h"
#include "learner/open_run.h"
#include "learner/publisher.h"

namespace law::learner {

using core::Result;
using core::Status;
using wire::LearnerPhase;

namespace {

TimePoint Now() { return core::SteadyClock::now(); }

class Learner : public IterationHooks {
 public:
  Learner(const config::TrainConfig& cfg, const LearnerOptions& opt) : cfg_(cfg), opt_(opt), schedule_(cfg) {}
  ~Learner() override {
    if (metrics_) (void)metrics_->Stop();
    loop_.reset();  // joins the ingest thread before what it uses goes
  }
  Status Run();

  // IterationHooks: the schedule over DDS.
  Result<CollectReport> Collect(const IterationStart& it, bool* stopped) override;
  std::vector<uint8_t> BeginTraining(int it, size_t n) override;
  void OnTrainStep(const policy::TrainStats& st, double samples_per_s) override;
  Status Publish(const store::Checkpoint& state) override;

 private:
  Status Open();
  nlohmann::json Metrics();
  void SetPhase(LearnerPhase p) {
    loop_->Locked([&](LearnerState& s) { s.phase = p; });
  }
  Status Error() {
    return loop_->Locked([](LearnerState& s) { return s.error; });
  }

  const config::TrainConfig cfg_;
  LearnerOptions opt_;
  const DaggerSchedule schedule_;
  std::shared_ptr<spdlog::logger> log_ = core::Logger("learner");
  const uint64_t incarnation_ = core::RandomId();
  // Constant after Open(). The store has one appender (the ingest thread) and
  // any readers; the policy and the driver belong to the main thread (the
  // driver's counters, which the ingest thread reads, are atomics).
  OpenedRun run_;
  wire::EpisodeIndex episodes_;
  std::unique_ptr<DaggerDriver> driver_;
  std::unique_ptr<wire::Participant> pp_;
  std::unique_ptr<Publisher> out_;
  std::unique_ptr<IngestLoop> loop_;
  std::unique_ptr<monitor::MetricsLog> metrics_;
  std::unique_ptr<monitor::ExporterProcess> exporter_;  // --metrics-port

  // Training's progress for the metrics line, under a lock of its own: every
  // training step writes it, and the ingest thread holds the LearnerState lock
  // across each append and its fdatasync, which no training step waits on.
  struct TrainProgress {
    double loss = 0, samples_per_s = 0;
    uint64_t skipped_updates = 0, skipped_records = 0;
  };
  core::Mutex progress_mu_;
  TrainProgress progress_ LAW_GUARDED_BY(progress_mu_);
};

Status Learner::Open() {
  LAW_ASSIGN_OR_RETURN(run_, OpenRun(cfg_, opt_.run_dir, opt_.resume, cfg_.store_direct_io, cfg_.device));
  if (opt_.run_name.empty()) opt_.run_name = wire::RunNameFrom(std::filesystem::path(opt_.run_dir).filename());
  LAW_RETURN_IF_ERROR(wire::CheckRunName(opt_.run_name));
  {
    LAW_ASSIGN_OR_RETURN(episodes::Split split, episodes::LoadSplit(cfg_.dataset_dir, cfg_.split));
    for (const auto& e : split.data.episodes) episodes_[e.episode_id] = e.scene_id;
  }
  const uint64_t run_id = run_.dir->run_id();
  log_->info("run {:016x} ('{}'): {} trajectories stored, iteration {}, weights version {}; appends {}", run_id,
             opt_.run_name, run_.store->size(), run_.state.iteration, run_.state.policy_version,
             run_.store->direct_io() ? "with O_DIRECT" : "through the page cache");
  wire::TrajectoryContext context;  // the contract of a trajectory sample (common/wire/contract.h)
  context.max_record_bytes = cfg_.max_record_bytes;
  context.record = TrainingContract(cfg_);
  context.episodes = &episodes_;
  context.split = fmt::format("{} split '{}'", cfg_.dataset_dir, cfg_.split);
  auto ingest = std::make_unique<Ingestor>(*run_.store, run_.keys, run_id, run_.state, std::move(context), log_);
  run_.keys = {};
  const int iteration = static_cast<int>(run_.state.iteration);
  driver_ = std::make_unique<DaggerDriver>(cfg_, *run_.dir, *run_.store, *run_.policy, *run_.checkpointer,
                                           std::move(run_.state));
  LAW_ASSIGN_OR_RETURN(pp_, wire::Participant::Create(opt_.domain, opt_.run_name));
  LAW_ASSIGN_OR_RETURN(out_, Publisher::Create(*pp_, run_id, incarnation_, cfg_, log_));
  LAW_ASSIGN_OR_RETURN(auto channel, OpenActorChannel(*pp_, *out_));
  LAW_ASSIGN_OR_RETURN(loop_, IngestLoop::Start(std::move(channel), *run_.dir, cfg_, *run_.store, std::move(ingest),
                                                [d = driver_.get()] { return d->policy_version(); }));
  loop_->Locked([&](LearnerState& s) { s.iteration = iteration; });
  return Status::Ok();
}

nlohmann::json Learner::Metrics() {
  LearnerNumbers n;
  n.iterations = static_cast<uint32_t>(cfg_.iterations);
  n.policy_version = driver_->policy_version();
  n.stored = run_.store->size();
  n.store_bytes = run_.store->bytes();
  n.collected = n.stored - driver_->trained_records();
  n.update_size = 0;
  const double rss = monitor::ResidentMemoryMb();
  n.rss_mb = std::isfinite(rss) ? rss : 0;
  loop_->Locked([&](LearnerState& s) {
    n.iteration = static_cast<uint32_t>(s.iteration);
    n.update_size = static_cast<uint64_t>(schedule_.UpdateSize(s.iteration));
    n.beta = schedule_.Beta(std::min(s.iteration, cfg_.iterations - 1));
    n.phase = s.phase;
    s.registry.Fill(&n, Now());  // before the ingest's rates, which fill in the per-actor ones
    s.ingest->Fill(&n);
  });
  {
    core::MutexLock lock(progress_mu_);
    n.train_samples_per_s = progress_.samples_per_s;
    n.loss = progress_.loss;
    n.skipped_updates = progress_.skipped_updates;
    n.skipped_records = progress_.skipped_records;
  }
  out_->Status(n);
  return ToJson(n);
}

Result<CollectReport> Learner::Collect(const IterationStart& it, bool* stopped) {
  const auto t0 = Now();
  SetPhase(LearnerPhase::kCollect);
  LAW_RETURN_IF_ERROR(out_->Control(wire::Command::kCollect, it.iteration, it.policy_version));
  log_->info("iteration {}: collecting {} episodes (beta {:.3f}, {}, {} mode)", it.iteration, it.episodes, it.beta,
             it.supervision, config::Name(cfg_.mode));
  const uint64_t trained = driver_->trained_records();
  *stopped = !loop_->WaitFor(
      [&](const LearnerState&) {
        return schedule_.CollectionComplete(it.iteration, static_cast<int>(run_.store->size() - trained));
      },
      -1, fmt::format("iteration {}'s {} episodes", it.iteration, it.episodes));
  CollectReport rep;
  if (*stopped) return rep;
  rep.collect_seconds = core::SecondsSince(t0);
  if (schedule_.Pause(it.iteration, /*training=*/false, static_cast<int>(run_.store->size() - trained))) {
    // The actors finish their running episodes and send them; training waits
    // until each live actor reports paused with an empty outbox.
    const auto t1 = Now();
    SetPhase(LearnerPhase::kDrain);
    LAW_RETURN_IF_ERROR(out_->Control(wire::Command::kPause, it.iteration, it.policy_version));
    const uint32_t i = static_cast<uint32_t>(it.iteration);
    const bool drained = loop_->WaitFor([&](const LearnerState& s) { return s.registry.Drained(i, Now()); },
                                        cfg_.drain_seconds, "the actors to pause");
    if ((*stopped = core::StopRequested())) return rep;
    rep.drain_seconds = core::SecondsSince(t1);
    if (!drained)
      loop_->Locked([&](LearnerState& s) {
        const auto late = s.registry.NotDrained(i, Now());
        log_->warn(
            "training without the last episodes of {}: not paused with an empty outbox within "
            "service.drain_seconds = {} s; they are stored when they arrive",
            late.empty() ? "actors that left" : s.registry.Describe(late), cfg_.drain_seconds);
      });
  }
  rep.collected = run_.store->size() - trained;
  rep.successes = loop_->Locked([&](LearnerState& s) { return s.ingest->Successes(trained, trained + rep.collected); });
  return rep;
}

std::vector<uint8_t> Learner::BeginTraining(int, size_t n) {
  return loop_->Locked([&](LearnerState& s) {
    s.phase = LearnerPhase::kTrain;
    s.snapshot = n;
    s.async_paused = false;
    std::vector<uint8_t> exclude;  // async: records too stale to train on
    if (cfg_.mode == config::ServiceMode::kAsync && cfg_.max_policy_lag >= 0) {
      const auto& lag = s.ingest->lag();
      exclude.assign(n, 0);
      for (size_t r = 0; r < n && r < lag.size(); ++r) exclude[r] = lag[r] > cfg_.max_policy_lag;
    }
    return exclude;
  });
}

void Learner::OnTrainStep(const policy::TrainStats& st, double samples_per_s) {
  core::MutexLock lock(progress_mu_);
  if (!st.skipped) progress_.loss = st.loss;
  progress_.skipped_updates += st.skipped;
  progress_.samples_per_s = samples_per_s;
}

Status Learner::Publish(const store::Checkpoint& state) {
  const IterationLog& last = driver_->iterations().back();
  loop_->Locked([&](LearnerState& s) { s.iteration = static_cast<int>(state.iteration); });
  {
    core::MutexLock lock(progress_mu_);
    progress_.loss = last.train.loss;
    progress_.samples_per_s = static_cast<double>(last.train.samples) / std::max(1e-6, last.train_seconds);
    progress_.skipped_records = last.train.skipped_records;
  }
  return out_->Weights(*run_.policy, state);
}

Status Learner::Run() {
  LAW_RETURN_IF_ERROR(Open());
  const std::string metrics_file = run_.dir->path() + "/metrics/learner.jsonl";
  LAW_ASSIGN_OR_RETURN(metrics_, monitor::MetricsLog::Start(metrics_file, [this] { return Metrics(); }));
  if (!opt_.metrics_bind.empty()) {  // --metrics-port: the Prometheus endpoint, a child serving the newest line
    const auto exe = std::filesystem::path(opt_.self_exe).parent_path() / "law-metrics-exporter";
    LAW_ASSIGN_OR_RETURN(exporter_, monitor::ExporterProcess::Start(exe.string(), metrics_file, opt_.metrics_bind));
    log_->info("Prometheus metrics on http://{}/metrics (law-metrics-exporter, pid {})", opt_.metrics_bind,
               exporter_->pid());
  }
  LAW_RETURN_IF_ERROR(out_->Weights(*run_.policy, driver_->state()));
  LAW_RETURN_IF_ERROR(driver_->Run(*this));
  LAW_RETURN_IF_ERROR(Error());
  if (driver_->stopped() || core::StopRequested()) {
    log_->info("stopped by a signal at iteration {}; continue with --resume", driver_->iteration());
    return Status::Ok();
  }
  SetPhase(LearnerPhase::kDone);
  LAW_RETURN_IF_ERROR(out_->Control(wire::Command::kStop, cfg_.iterations, driver_->policy_version()));
  log_->info("schedule done ({} iterations, {} trajectories): stop published, waiting for the actors to flush",
             cfg_.iterations, run_.store->size());
  // Each actor finishes its running episodes, sends them, waits for their acks
  // and reports stopped (a slow one may take a while): wait for that, within
  // service.flush_seconds; an actor silent for kLivenessSeconds is not waited for.
  if (!loop_->WaitFor([](const LearnerState& s) { return s.registry.Flushed(Now()); }, cfg_.flush_seconds,
                      "the actors to flush") &&
      !core::StopRequested())
    loop_->Locked([&](LearnerState& s) {
      log_->warn("stopping before {} flushed within service.flush_seconds = {} s: what it sends later is not stored",
                 s.registry.Describe(s.registry.Live(Now())), cfg_.flush_seconds);
    });
  // The evaluation actors' metrics of the final weights belong in this run's eval.jsonl.
  const uint64_t last = driver_->policy_version();
  loop_->WaitFor([&](const LearnerState& s) { return !s.registry.EvaluationPending(last, Now()); }, 600,
                 fmt::format("the evaluation of weights version {}", last));
  std::this_thread::sleep_for(std::chrono::seconds(1));  // the last acks reach the actors
  return Error();
}

}  // namespace

Status RunLearner(const config::TrainConfig& config, const LearnerOptions& options) {
  Learner learner(config, options);
  return learner.Run();
}

}  // namespace law::learner
