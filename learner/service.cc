// law-learner's wiring: the DDS entities, the ingest thread that hands every
// sample to its part (Ingestor, ActorRegistry), the metrics line, and the
// DaggerDriver's hooks (what collecting an iteration means over DDS, and
// publishing its weights). The parts hold the rules; this file holds who calls
// them on which thread. Every member below mu_ is guarded by it (checked by
// clang's thread-safety analysis in the clang build).
#include "learner/service.h"

#include <atomic>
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
#include "common/wire/dds.h"
#include "learner/actor_registry.h"
#include "learner/dagger_driver.h"
#include "learner/ingestor.h"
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
  ~Learner() override { StopThreads(); }
  Status Run();

  // IterationHooks
  Result<CollectReport> Collect(const IterationStart& it, bool* stopped) override;
  std::vector<uint8_t> BeginTraining(int it, size_t n) override;
  void OnTrainStep(const policy::TrainStats& st, double samples_per_s) override;
  Status Publish(const store::Checkpoint& state) override;

 private:
  Status Open();
  void IngestLoop();
  void IngestOnce() LAW_EXCLUDES(mu_);
  nlohmann::json Metrics() LAW_EXCLUDES(mu_);
  // Waits (on the ingest thread's notifications) until done() holds under mu_,
  // the timeout passes or a stop is requested (false); logs every 10 s.
  bool WaitFor(const std::function<bool()>& done, double timeout_s, const std::string& waiting_for)
      LAW_EXCLUDES(mu_);
  void SetPhase(LearnerPhase p) LAW_EXCLUDES(mu_);
  Status Interrupted() LAW_EXCLUDES(mu_);
  void AppendEvaluation(const law_wire_EvalResult& r);
  void StopThreads();

  const config::TrainConfig cfg_;
  LearnerOptions opt_;
  const DaggerSchedule schedule_;
  std::shared_ptr<spdlog::logger> log_ = core::Logger("learner");
  const uint64_t incarnation_ = core::RandomId();
  // Constant after Open(): the store has one appender (the ingest thread) and
  // any readers; the policy and the driver belong to the main thread (the
  // driver's counters are atomics).
  OpenedRun run_;
  std::unique_ptr<DaggerDriver> driver_;
  EpisodeIndex episodes_;
  std::unique_ptr<Publisher> out_;
  std::unique_ptr<wire::Participant> pp_;
  std::optional<wire::Reader<law_wire_Trajectory>> traj_in_;
  std::optional<wire::Reader<law_wire_ActorStatus>> status_in_;
  std::optional<wire::Reader<law_wire_EvalResult>> eval_in_;
  std::optional<wire::WaitSet> ws_;

  core::Mutex mu_;
  core::CondVar cv_;  // the ingest thread took samples
  std::unique_ptr<Ingestor> ingest_ LAW_PT_GUARDED_BY(mu_);
  ActorRegistry registry_ LAW_GUARDED_BY(mu_){log_};
  wire::WriterIdentities writers_ LAW_GUARDED_BY(mu_){log_};
  int iteration_ LAW_GUARDED_BY(mu_) = 0;
  LearnerPhase phase_ LAW_GUARDED_BY(mu_) = LearnerPhase::kCollect;
  size_t snapshot_ LAW_GUARDED_BY(mu_) = 0;  // records the running training pass covers
  bool async_paused_ LAW_GUARDED_BY(mu_) = false;  // async: the next iteration's episodes are in while training runs
  double loss_ LAW_GUARDED_BY(mu_) = 0, train_rate_ LAW_GUARDED_BY(mu_) = 0;
  uint64_t skipped_updates_ LAW_GUARDED_BY(mu_) = 0, skipped_records_ LAW_GUARDED_BY(mu_) = 0;
  Status ingest_error_ LAW_GUARDED_BY(mu_);
  TimePoint iv_start_ LAW_GUARDED_BY(mu_) = Now();

  std::atomic<bool> stop_threads_{false};
  std::thread ingest_thread_;
  std::unique_ptr<monitor::MetricsLog> metrics_;
  std::unique_ptr<monitor::ExporterProcess> exporter_;  // --metrics-port
};

Status Learner::Open() {
  LAW_ASSIGN_OR_RETURN(run_, OpenRun(cfg_, opt_.run_dir, opt_.resume, cfg_.store_direct_io, cfg_.device));
  if (opt_.run_name.empty()) opt_.run_name = wire::RunNameFrom(std::filesystem::path(opt_.run_dir).filename());
  LAW_RETURN_IF_ERROR(wire::CheckRunName(opt_.run_name));
  {
    LAW_ASSIGN_OR_RETURN(episodes::Split split, episodes::LoadSplit(cfg_.dataset_dir, cfg_.split));
    for (const auto& e : split.data.episodes) episodes_[e.episode_id] = e.scene_id;
  }
  log_->info("{}: appends {}", run_.dir->store_path(),
             run_.store->direct_io() ? "with O_DIRECT" : "through the page cache");
  TrajectoryContext context;
  context.max_record_bytes = cfg_.max_record_bytes;
  context.record = TrainingContract(cfg_);
  context.episodes = &episodes_;
  context.split = fmt::format("{} split '{}'", cfg_.dataset_dir, cfg_.split);
  const auto& state = run_.state;
  log_->info("run {:016x} ('{}'): {} trajectories stored, iteration {}, weights version {}", run_.dir->run_id(),
             opt_.run_name, run_.store->size(), state.iteration, state.policy_version);
  {
    core::MutexLock lock(mu_);
    ingest_ = std::make_unique<Ingestor>(*run_.store, run_.keys, run_.dir->run_id(), state, std::move(context), log_);
    iteration_ = static_cast<int>(state.iteration);
  }
  run_.keys = {};
  driver_ =
      std::make_unique<DaggerDriver>(cfg_, *run_.dir, *run_.store, *run_.policy, *run_.checkpointer, std::move(run_.state));
  LAW_ASSIGN_OR_RETURN(pp_, wire::Participant::Create(opt_.domain, opt_.run_name));
  LAW_ASSIGN_OR_RETURN(traj_in_, wire::Reader<law_wire_Trajectory>::Create(*pp_, wire::kAnyActorPartition));
  LAW_ASSIGN_OR_RETURN(status_in_, wire::Reader<law_wire_ActorStatus>::Create(*pp_, wire::kAnyActorPartition));
  LAW_ASSIGN_OR_RETURN(eval_in_, wire::Reader<law_wire_EvalResult>::Create(*pp_, wire::kAnyActorPartition));
  LAW_ASSIGN_OR_RETURN(out_, Publisher::Create(*pp_, run_.dir->run_id(), incarnation_, cfg_, log_));
  LAW_ASSIGN_OR_RETURN(ws_, wire::WaitSet::Create(*pp_));
  LAW_RETURN_IF_ERROR(ws_->Attach(*traj_in_));
  LAW_RETURN_IF_ERROR(ws_->Attach(*status_in_));
  LAW_RETURN_IF_ERROR(ws_->Attach(*eval_in_));
  // A restarted actor continues from what is durable: every known actor's
  // state is published before anything else (transient-local).
  core::MutexLock lock(mu_);
  for (uint32_t actor : ingest_->ledger().Actors()) out_->Ack(actor, ingest_->ledger().Of(actor));
  return Status::Ok();
}

void Learner::IngestOnce() {
  core::MutexLock lock(mu_);
  const uint64_t version = driver_->policy_version();
  // In place (dds_takecdr): the records are validated and stored from DDS's
  // receive buffers, without a deserialised copy.
  auto n = wire::TakeTrajectories(*traj_in_, [&](const std::vector<wire::TrajectoryView>& b,
                                                 const std::vector<dds_instance_handle_t>& w,
                                                 const std::vector<std::string>& errors) {
    for (const auto& e : errors) ingest_->RefuseUnparsed(e);  // Cyclone checks CDR on receipt: not seen so far
    std::vector<std::optional<uint32_t>> who;
    for (auto h : w) who.push_back(writers_.ActorOf(*traj_in_, h));
    for (uint32_t actor : ingest_->Ingest(b, who, version)) out_->Ack(actor, ingest_->ledger().Of(actor));
  });
  auto m = status_in_->Take([&](const law_wire_ActorStatus& s, const wire::SampleInfo& info) {
    if (auto r = CheckActorStatus(s, run_.dir->run_id())) return ingest_->Refuse(s.actor_id, *r, "an actor status");
    if (!writers_.Speaks(*status_in_, info.writer, s.actor_id)) return;
    if (registry_.OnStatus(s, info.Arrival()) == ActorRegistry::Seen::kJoined)
      out_->Ack(s.actor_id, ingest_->ledger().Of(s.actor_id));  // where it continues (watermark 0 for a new one)
  });
  auto e = eval_in_->Take([&](const law_wire_EvalResult& r, const wire::SampleInfo& info) {
    if (auto refused = CheckEvalResult(r, run_.dir->run_id(), version)) return ingest_->Refuse(r.actor_id, *refused, "an evaluation");
    if (!writers_.Speaks(*eval_in_, info.writer, r.actor_id) || registry_.Evaluated(r.actor_id, r.policy_version)) return;
    registry_.OnEvaluation(r.actor_id, r.policy_version);
    AppendEvaluation(r);
  });
  for (auto* r : {&n, &m, &e})
    if (!r->ok() && ingest_error_.ok()) ingest_error_ = r->status();
  registry_.Sweep(Now());  // an actor whose status stopped (stuck, partitioned, killed) is not waited for
  // Async: actors collect the next iteration's episodes while this one trains,
  // up to update_size of them; then they pause until the new weights.
  if (cfg_.mode == config::ServiceMode::kAsync && phase_ == LearnerPhase::kTrain && !async_paused_ &&
      schedule_.CollectionComplete(static_cast<int>(run_.store->size() - snapshot_))) {
    async_paused_ = true;
    if (auto st = out_->Control(wire::Command::kPause, iteration_, driver_->policy_version()); !st.ok())
      log_->warn("pause: {}", st.ToString());
  }
}

void Learner::IngestLoop() {
  // The thread's boundary: anything thrown ends the run cleanly with that error.
  while (!stop_threads_) {
    ws_->Wait(0.2);
    try {
      IngestOnce();
    } catch (const std::exception& e) {
      core::MutexLock lock(mu_);
      ingest_error_ = Status::Internal("the ingest thread failed: {}", e.what());
    }
    cv_.NotifyAll();
  }
}

nlohmann::json Learner::Metrics() {
  core::MutexLock lock(mu_);
  LearnerNumbers n;
  n.iteration = static_cast<uint32_t>(iteration_);
  n.iterations = static_cast<uint32_t>(cfg_.iterations);
  n.beta = schedule_.Beta(std::min(iteration_, cfg_.iterations - 1));
  n.phase = phase_;
  n.policy_version = driver_->policy_version();
  n.stored = run_.store->size();
  n.store_bytes = run_.store->bytes();
  n.collected = run_.store->size() - driver_->trained_records();
  n.update_size = static_cast<uint64_t>(cfg_.update_size);
  n.duplicates = ingest_->duplicates();
  n.refused = ingest_->refusals().counts();
  n.store_error = ingest_->store_error();
  n.store_refused_batches = ingest_->store_refused_batches();
  n.train_samples_per_s = train_rate_;
  n.loss = loss_;
  n.skipped_updates = skipped_updates_;
  n.skipped_records = skipped_records_;
  const double rss = monitor::ResidentMemoryMb();
  n.rss_mb = std::isfinite(rss) ? rss : 0;
  for (const auto* s : registry_.Recent(Now(), 10))
    n.actors.push_back({s->actor_id, s->steps_per_s, 0, 0, s->outbox, s->policy_version, s->eval_actor});
  n.SetIngest(ingest_->TakeInterval(), core::SecondsSince(iv_start_));
  iv_start_ = Now();
  out_->Status(n);
  return ToJson(n);
}

bool Learner::WaitFor(const std::function<bool()>& done, double timeout_s, const std::string& waiting_for) {
  const auto t0 = Now();
  auto last_log = t0;
  core::MutexLock lock(mu_);
  while (!done()) {
    if (core::StopRequested() || !ingest_error_.ok() || (timeout_s >= 0 && core::SecondsSince(t0) > timeout_s))
      return false;
    cv_.WaitFor(mu_, std::chrono::milliseconds(250));
    if (core::SecondsSince(last_log) > 10) {
      log_->info("waiting for {} ({:.0f} s; {} live actors)", waiting_for, core::SecondsSince(t0),
                 registry_.Live(Now()).size());
      last_log = Now();
    }
  }
  return true;
}

void Learner::SetPhase(LearnerPhase p) {
  core::MutexLock lock(mu_);
  phase_ = p;
}

Status Learner::Interrupted() {
  core::MutexLock lock(mu_);
  if (!ingest_error_.ok()) return ingest_error_;
  log_->info("stopped by a signal at iteration {}; continue with --resume", iteration_);
  return Status::Ok();
}

Result<CollectReport> Learner::Collect(const IterationStart& it, bool* stopped) {
  const auto t0 = Now();
  SetPhase(LearnerPhase::kCollect);
  LAW_RETURN_IF_ERROR(out_->Control(wire::Command::kCollect, it.iteration, it.policy_version));
  log_->info("iteration {}: collecting {} episodes (beta {:.3f}, {}, {} mode)", it.iteration, cfg_.update_size,
             it.beta, it.supervision, config::Name(cfg_.mode));
  const uint64_t trained = driver_->trained_records();
  *stopped = !WaitFor([&]() LAW_REQUIRES(mu_) {
    return schedule_.CollectionComplete(static_cast<int>(run_.store->size() - trained));
  }, -1, fmt::format("iteration {}'s {} episodes", it.iteration, cfg_.update_size));
  if (*stopped) return CollectReport{};
  CollectReport rep;
  rep.collect_seconds = core::SecondsSince(t0);
  if (cfg_.mode == config::ServiceMode::kSync) {
    // The actors finish their running episodes and send them; training waits
    // until each live actor reports paused with an empty outbox.
    const auto t1 = Now();
    SetPhase(LearnerPhase::kDrain);
    LAW_RETURN_IF_ERROR(out_->Control(wire::Command::kPause, it.iteration, it.policy_version));
    const uint32_t i = static_cast<uint32_t>(it.iteration);
    const bool drained = WaitFor([&]() LAW_REQUIRES(mu_) { return registry_.Drained(i, Now()); },
                                 cfg_.drain_seconds, "the actors to pause");
    if (core::StopRequested()) {
      *stopped = true;
      return rep;
    }
    rep.drain_seconds = core::SecondsSince(t1);
    if (!drained) {
      core::MutexLock lock(mu_);
      std::vector<std::string> late;
      for (uint32_t id : registry_.NotDrained(i, Now())) late.push_back(registry_.Describe(id));
      log_->warn(
          "training without the last episodes of {}: not paused with an empty outbox within "
          "service.drain_seconds = {} s; they are stored when they arrive",
          late.empty() ? std::string("actors that left") : fmt::format("{}", fmt::join(late, ", ")),
          cfg_.drain_seconds);
    }
  }
  core::MutexLock lock(mu_);
  rep.collected = run_.store->size() - trained;
  rep.successes = ingest_->Successes(trained, run_.store->size());
  return rep;
}

std::vector<uint8_t> Learner::BeginTraining(int it, size_t n) {
  core::MutexLock lock(mu_);
  phase_ = LearnerPhase::kTrain;
  snapshot_ = n;
  async_paused_ = false;
  std::vector<uint8_t> exclude;
  if (cfg_.mode == config::ServiceMode::kAsync && cfg_.max_policy_lag >= 0) {
    exclude.assign(n, 0);
    for (size_t r = 0; r < n && r < ingest_->lag().size(); ++r) exclude[r] = ingest_->lag()[r] > cfg_.max_policy_lag;
  }
  return exclude;
}

void Learner::OnTrainStep(const policy::TrainStats& st, double samples_per_s) {
  core::MutexLock lock(mu_);
  if (!st.skipped) loss_ = st.loss;
  skipped_updates_ += st.skipped;
  train_rate_ = samples_per_s;
}

Status Learner::Publish(const store::Checkpoint& state) {
  {
    core::MutexLock lock(mu_);
    iteration_ = static_cast<int>(state.iteration);
    const auto& last = driver_->iterations().back();
    loss_ = last.train.loss;
    train_rate_ = static_cast<double>(last.train.samples) / std::max(1e-6, last.train_seconds);
    skipped_records_ = last.train.skipped_records;
  }
  return out_->Weights(*run_.policy, state);
}

// The evaluation actors' metrics, in RUN/eval.jsonl (every string in it checked valid UTF-8).
void Learner::AppendEvaluation(const law_wire_EvalResult& r) {
  if (auto st = run_.dir->AppendLine("eval.jsonl", EvalLine(r, core::UnixSeconds())); !st.ok())
    log_->warn("the evaluation of version {} is not in eval.jsonl: {}", r.policy_version, st.ToString());
  log_->info("eval of version {} on {} ({} episodes): SR {:.3f} SPL {:.3f} nDTW {:.3f}", r.policy_version, r.split,
             r.episodes, r.sr, r.spl, r.ndtw);
}

void Learner::StopThreads() {
  stop_threads_ = true;
  if (ws_) ws_->Wake();
  if (ingest_thread_.joinable()) ingest_thread_.join();
  if (metrics_) (void)metrics_->Stop();
  exporter_.reset();
}

Status Learner::Run() {
  LAW_RETURN_IF_ERROR(Open());
  ingest_thread_ = std::thread([this] { IngestLoop(); });
  LAW_ASSIGN_OR_RETURN(
      metrics_, monitor::MetricsLog::Start(run_.dir->path() + "/metrics/learner.jsonl", [this] { return Metrics(); }));
  if (!opt_.metrics_bind.empty()) {
    // --metrics-port: the Prometheus endpoint, a child process serving the newest metrics line.
    const auto exe = std::filesystem::path(opt_.self_exe).parent_path() / "law-metrics-exporter";
    LAW_ASSIGN_OR_RETURN(exporter_, monitor::ExporterProcess::Start(
                                        exe.string(), run_.dir->path() + "/metrics/learner.jsonl", opt_.metrics_bind));
    log_->info("Prometheus metrics on http://{}/metrics (law-metrics-exporter, pid {})", opt_.metrics_bind,
               exporter_->pid());
  }
  LAW_RETURN_IF_ERROR(out_->Weights(*run_.policy, driver_->state()));
  LAW_RETURN_IF_ERROR(driver_->Run(*this));
  if (driver_->stopped() || core::StopRequested()) return Interrupted();
  {
    core::MutexLock lock(mu_);
    phase_ = LearnerPhase::kDone;
    if (!ingest_error_.ok()) return ingest_error_;
  }
  LAW_RETURN_IF_ERROR(out_->Control(wire::Command::kStop, cfg_.iterations, driver_->policy_version()));
  log_->info("schedule done ({} iterations, {} trajectories): stop published, waiting for the actors to flush",
             cfg_.iterations, run_.store->size());
  // Each actor finishes its running episodes, sends them, waits for their acks
  // and reports stopped (a slow one may take a while): wait for that, within
  // service.flush_seconds; an actor silent for kLivenessSeconds is not waited for.
  if (!WaitFor([&]() LAW_REQUIRES(mu_) { return registry_.Flushed(Now()); }, cfg_.flush_seconds,
               "the actors to flush") &&
      !core::StopRequested()) {
    core::MutexLock lock(mu_);
    std::vector<std::string> left;
    for (uint32_t id : registry_.Live(Now())) left.push_back(registry_.Describe(id));
    log_->warn("stopping before {} flushed within service.flush_seconds = {} s: what it sends later is not stored",
               fmt::join(left, ", "), cfg_.flush_seconds);
  }
  // The evaluation actors' metrics of the final weights belong in this run's eval.jsonl.
  const uint64_t last = driver_->policy_version();
  WaitFor([&]() LAW_REQUIRES(mu_) { return !registry_.EvaluationPending(last, Now()); }, 600,
          fmt::format("the evaluation of weights version {}", last));
  std::this_thread::sleep_for(std::chrono::seconds(1));  // the last acks reach the actors
  core::MutexLock lock(mu_);
  return ingest_error_;
}

}  // namespace

Status RunLearner(const config::TrainConfig& config, const LearnerOptions& options) {
  Learner learner(config, options);
  return learner.Run();
}

}  // namespace law::learner
