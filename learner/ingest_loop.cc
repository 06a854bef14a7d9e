#include "learner/ingest_loop.h"

#include "common/core/clock.h"
#include "common/core/process.h"
#include "common/core/text.h"

namespace law::learner {

using core::Result;
using core::Status;

namespace {
TimePoint Now() { return core::SteadyClock::now(); }
}  // namespace

IngestLoop::IngestLoop(std::unique_ptr<ActorChannel> channel, const RunDir& rd, const config::TrainConfig& cfg,
                       const store::TrajectoryStore& store, std::function<uint64_t()> version)
    : channel_(std::move(channel)),
      rd_(rd),
      cfg_(cfg),
      schedule_(cfg),
      store_(store),
      version_(std::move(version)),
      log_(core::Logger("learner")) {}

Result<std::unique_ptr<IngestLoop>> IngestLoop::Start(std::unique_ptr<ActorChannel> channel, const RunDir& rd,
                                                      const config::TrainConfig& cfg,
                                                      const store::TrajectoryStore& store,
                                                      std::unique_ptr<Ingestor> ingest,
                                                      std::function<uint64_t()> version) {
  std::unique_ptr<IngestLoop> l(new IngestLoop(std::move(channel), rd, cfg, store, std::move(version)));
  {
    core::MutexLock lock(l->mu_);
    l->state_.ingest = std::move(ingest);
    // A restarted actor continues from what is durable: every known actor's
    // state is published before anything else (transient-local).
    for (uint32_t actor : l->state_.ingest->ledger().Actors())
      l->channel_->Ack(actor, l->state_.ingest->ledger().Of(actor));
  }
  IngestLoop* self = l.get();
  l->thread_ = std::thread([self] { self->Loop(); });
  return l;
}

IngestLoop::~IngestLoop() {
  stop_ = true;
  channel_->Wake();
  if (thread_.joinable()) thread_.join();
}

void IngestLoop::Loop() {
  // The thread's boundary: anything thrown ends the run cleanly with that error.
  while (!stop_) {
    channel_->Wait(0.2);
    try {
      Once();
    } catch (const std::exception& e) {
      core::MutexLock lock(mu_);
      if (state_.error.ok()) state_.error = Status::Internal("the ingest thread failed: {}", e.what());
    }
    cv_.NotifyAll();
  }
}

void IngestLoop::Once() {
  core::MutexLock lock(mu_);
  LearnerState& s = state_;
  Ingestor& in = *s.ingest;
  const uint64_t version = version_(), run = rd_.run_id();
  // The handlers run inside the takes below, with mu_ held.
  auto n = channel_->TakeTrajectories([&](const std::vector<wire::TrajectoryView>& b,
                                          const std::vector<std::optional<uint32_t>>& who,
                                          const std::vector<std::string>& errors) LAW_REQUIRES(mu_) {
    for (const auto& e : errors) in.RefuseUnparsed(e, "a trajectory");
    for (uint32_t actor : in.Ingest(b, who, version)) channel_->Ack(actor, in.ledger().Of(actor));
  });
  // Each status and evaluation sample is a boundary: one whose handling throws
  // is refused (internal) and the loop goes on, as a trajectory's is (Ingestor).
  auto contained = [&](uint32_t actor, const char* what, auto&& handle) LAW_REQUIRES(mu_) {
    try {
      handle();
    } catch (const std::exception& x) {
      in.Refuse(actor, {store::Refusal::kInternal, x.what()}, what);
    }
  };
  auto m = channel_->TakeStatus(
      [&](const law_wire_ActorStatus& a, const SampleOrigin& o) LAW_REQUIRES(mu_) {
        contained(a.actor_id, "an actor status", [&]() LAW_REQUIRES(mu_) {
          if (auto r = wire::CheckActorStatus(a, run)) return in.Refuse(a.actor_id, *r, "an actor status");
          if (!o.speaks) return;
          if (s.registry.OnStatus(a, o.arrival) == ActorRegistry::Seen::kJoined)
            channel_->Ack(a.actor_id, in.ledger().Of(a.actor_id));  // where it continues (watermark 0 for a new one)
        });
      },
      [&](const std::string& error) LAW_REQUIRES(mu_) { in.RefuseUnparsed(error, "an actor status"); });
  auto e = channel_->TakeEvals(
      [&](const law_wire_EvalResult& r, const SampleOrigin& o) LAW_REQUIRES(mu_) {
        contained(r.actor_id, "an evaluation", [&]() LAW_REQUIRES(mu_) {
          if (auto refused = wire::CheckEvalResult(r, run, version))
            return in.Refuse(r.actor_id, *refused, "an evaluation");
          if (!o.speaks || s.registry.Evaluated(r.actor_id, r.policy_version)) return;
          s.registry.OnEvaluation(r.actor_id, r.policy_version);
          if (auto st = rd_.AppendLine("eval.jsonl", EvalLine(r, core::UnixSeconds())); !st.ok())
            log_->warn("the evaluation of version {} is not in eval.jsonl: {}", r.policy_version, st.ToString());
          log_->info("eval of version {} on {} ({} episodes): SR {:.3f} SPL {:.3f} nDTW {:.3f}", r.policy_version,
                     core::Printable(r.split ? r.split : ""), r.episodes, r.sr, r.spl, r.ndtw);
        });
      },
      [&](const std::string& error) LAW_REQUIRES(mu_) { in.RefuseUnparsed(error, "an evaluation"); });
  for (auto* r : {&n, &m, &e})
    if (!r->ok() && s.error.ok()) s.error = r->status();
  s.registry.Sweep(Now());  // an actor whose status stopped (stuck, partitioned, killed) is not waited for
  // While training (async mode): the next iteration's episodes are in (schedule.h's pause rule).
  if (s.phase == wire::LearnerPhase::kTrain && !s.async_paused &&
      schedule_.Pause(s.iteration, /*training=*/true, static_cast<int>(store_.size() - s.snapshot))) {
    s.async_paused = true;
    if (auto st = channel_->Control(wire::Command::kPause, s.iteration, version); !st.ok())
      log_->warn("pause: {}", st.ToString());
  }
}

bool IngestLoop::WaitFor(const std::function<bool(const LearnerState&)>& done, double timeout_s,
                         const std::string& what) {
  const auto t0 = Now();
  auto last_log = t0;
  core::MutexLock lock(mu_);
  while (!done(state_)) {
    if (core::StopRequested() || !state_.error.ok() || (timeout_s >= 0 && core::SecondsSince(t0) > timeout_s))
      return false;
    cv_.WaitFor(mu_, std::chrono::milliseconds(250));
    if (core::SecondsSince(last_log) > 10) {
      log_->info("waiting for {} ({:.0f} s; {} live actors)", what, core::SecondsSince(t0),
                 state_.registry.Live(Now()).size());
      last_log = Now();
    }
  }
  return true;
}

}  // namespace law::learner
