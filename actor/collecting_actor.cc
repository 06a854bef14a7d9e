#include "actor/collecting_actor.h"

#include <algorithm>

#include "common/core/crash_point.h"
#include "common/core/process.h"
#include "common/wire/topics.h"

namespace law::actor {

using core::Status;
using wire::ActorState;

CollectingActor::CollectingActor(const config::TrainConfig& config, const ActorOptions& options,
                                 std::unique_ptr<LearnerChannel> link, eval::SplitWorlds split,
                                 std::shared_ptr<spdlog::logger> log)
    : cfg_(config),
      opt_(options),
      link_(std::move(link)),
      split_(std::move(split)),
      log_(std::move(log)),
      sender_([l = link_.get()](uint64_t run_id, uint64_t seq, const Outbox::Entry& e) {
        return l->WriteTrajectory(run_id, seq, e);
      }) {}

Status CollectingActor::TakeSent() {
  std::vector<Sender::Done> done;
  Status st = sender_.Take(&done);
  for (auto& d : done) {
    if (d.blocked) outbox_.Block(core::SteadyClock::now());
    outbox_.Add(d.seq, std::move(d.entry));
  }
  return st;
}

Status CollectingActor::ApplyWeights() {
  auto w = link_->TakePendingWeights();
  if (!w) return Status::Ok();
  if (!policy_) {
    // The actor's own policy config (the link takes only weights that fit it);
    // the embeddings and encoders are part of the weights.
    const policy::PolicyConfig pcfg = cfg_.policy.ForImport();
    LAW_ASSIGN_OR_RETURN(auto p, policy::Policy::Create(pcfg, 0));
    policy_ = std::move(p);
    CollectorOptions co = CollectorOptionsFrom(cfg_);
    co.actor_id = opt_.actor_id;
    co.run_id = link_->control()->run_id;
    collector_ = std::make_unique<Collector>(split_, policy_.get(), pcfg.depth_size, pcfg.rgb_size, co);
  }
  // The link's checked copy when it still holds it (one import per version), else the bytes.
  LAW_ASSIGN_OR_RETURN(const bool copied, link_->CopyCheckedWeights(*w, policy_.get()));
  if (!copied) LAW_RETURN_IF_ERROR(policy_->ImportWeights(w->state).WithContext(fmt::format("weights {}", w->version)));
  collector_->SetPolicyVersion(w->version);
  applied_ = std::move(*w);
  have_weights_ = true;
  log_->info("applied weights version {} (crc {:08x})", applied_.version, applied_.crc);
  return Status::Ok();
}

void CollectingActor::Tick(bool now) {
  const double dt = core::SecondsSince(tick_);
  if (dt < wire::kStatusPeriodSeconds && !now) return;
  const CollectorTimes t = collector_ ? collector_->times() : CollectorTimes{};
  auto share = [&](double a, double b) {
    return static_cast<float>(std::clamp((a - b) / std::max(dt, 1e-3), 0.0, 1.0));
  };
  ActorReport r;
  r.state = state_;
  r.iteration = static_cast<uint32_t>(std::max(0, plan_iteration_));
  r.policy_version = have_weights_ ? applied_.version : 0;
  r.weights_crc = have_weights_ ? applied_.crc : 0;
  r.steps = steps_;
  r.episodes = episodes_;
  r.steps_per_s = static_cast<double>(steps_ - tick_steps_) / std::max(dt, 1e-3);
  r.share_render = share(t.render_step, tick_times_.render_step);
  r.share_label = share(t.label, tick_times_.label);
  r.share_record = share(t.record, tick_times_.record);
  r.share_inference = share(t.inference, tick_times_.inference);
  r.share_waiting = share(waiting_, tick_waiting_);
  link_->Report(r, &outbox_);
  tick_ = core::SteadyClock::now();
  tick_steps_ = steps_;
  tick_times_ = t;
  tick_waiting_ = waiting_;
}

Status CollectingActor::Collect() {
  const Control& control = *link_->control();
  LAW_ASSIGN_OR_RETURN(Supervision sup, ParseSupervision(control.supervision));
  if (plan_iteration_ != control.iteration) {
    // Sync: the iteration's weights first. Async: whatever weights are here.
    if (!control.async && applied_.version < control.policy_version) {
      state_ = ActorState::kWaitWeights;
      Wait(0.1);
      return Status::Ok();
    }
    const AckState& ack = link_->ack();
    // A (re)started actor continues after what the learner holds of it.
    if (plan_iteration_ < 0 && ack.incarnation != control.incarnation) {
      state_ = ActorState::kWaitLearner;
      if (core::SecondsSince(last_wait_log_) > 5) {
        log_->info("waiting for the learner's ack of actor {}", opt_.actor_id);
        last_wait_log_ = core::SteadyClock::now();
      }
      Wait(0.1);
      return Status::Ok();
    }
    IterationPlan plan;
    plan.iteration = control.iteration;
    plan.beta = control.beta;
    plan.supervision = sup;
    plan.policy_version = applied_.version;
    plan.first_draw = plan_iteration_ < 0 ? ack.durable.watermark : collector_->next_draw();
    plan.episodes = -1;
    for (uint64_t s : ack.durable.above)
      if (s >= plan.first_draw) plan.skip.insert(s);
    LAW_RETURN_IF_ERROR(collector_->Begin(std::move(plan)));
    if (plan_iteration_ < 0)
      log_->info("collecting from draw {} (iteration {}, beta {:.3f}, {}, weights {})", ack.durable.watermark,
                 control.iteration, control.beta, control.supervision, applied_.version);
    plan_iteration_ = control.iteration;
  }
  if (control.phase == wire::Command::kPause) {
    collector_->Drain();
    if (collector_->idle()) {
      state_ = ActorState::kPaused;
      Wait(0.1);
      return Status::Ok();
    }
  } else if (outbox_.bytes() + sender_.queued_bytes() > cfg_.outbox_bytes) {
    state_ = ActorState::kWaitLearner;  // back-pressure: nothing more until the learner catches up
    Wait(0.1);
    return Status::Ok();
  }
  state_ = ActorState::kCollecting;
  return StepAndSend();
}

// One step of every running environment; the episodes it finished go to the
// sending thread (onto the wire, then into the outbox).
Status CollectingActor::StepAndSend() {
  core::DelayPoint("actor.step");  // LAW_DELAY_AT=actor.step:MS: a slow actor, for tests
  std::vector<store::TrajectoryRecord> finished;
  int labelled = 0;  // environment steps this Step() records
  LAW_RETURN_IF_ERROR(collector_->Step(&finished, &labelled));
  steps_ += static_cast<uint64_t>(labelled);
  const Control& control = *link_->control();
  for (auto& r : finished) {
    ++episodes_;
    sender_.Submit(std::move(r), control.run_id, control.incarnation);
  }
  return TakeSent();
}

// Running episodes finish and are sent; then every trajectory is acked (or 60 s pass).
Status CollectingActor::Flush() {
  state_ = ActorState::kFlushing;
  if (collector_ && link_->control()) {
    collector_->Drain();
    while (!collector_->idle()) {
      LAW_RETURN_IF_ERROR(StepAndSend());
      LAW_RETURN_IF_ERROR(link_->Poll(&outbox_));
      Tick();
    }
  }
  const auto t0 = core::SteadyClock::now();
  while ((!outbox_.empty() || !sender_.idle()) && core::SecondsSince(t0) < 60) {
    LAW_RETURN_IF_ERROR(TakeSent());
    LAW_RETURN_IF_ERROR(link_->Poll(&outbox_));
    LAW_RETURN_IF_ERROR(link_->Resend(outbox_, cfg_.resend_seconds));
    Tick();
    Wait(0.1);
  }
  state_ = ActorState::kStopped;
  Tick(/*now=*/true);
  if (!outbox_.empty()) {
    log_->warn("exiting with {} trajectories the learner has not acked ({} bytes)", outbox_.size(), outbox_.bytes());
  } else {
    // Every draw below the collector's next one was collected here or found stored.
    const std::string upto =
        plan_iteration_ >= 0 ? fmt::format("; every draw below {} is stored", collector_->next_draw()) : "";
    log_->info("flushed: every trajectory is durable ({} episodes, {} steps{})", episodes_, steps_, upto);
  }
  return Status::Ok();
}

Status CollectingActor::Run() {
  log_->info("collecting on run '{}' ({} episodes of {}/{}); waiting for the learner on {}", link_->run_name(),
             split_.split.data.episodes.size(), cfg_.dataset_dir, cfg_.split,
             wire::TopicName(link_->run_name(), wire::Topic::kControl));
  while (true) {
    LAW_RETURN_IF_ERROR(link_->Poll(&outbox_));
    Tick();
    if (core::StopRequested()) {
      log_->info("signal: finishing the running episodes and flushing the outbox");
      return Flush();
    }
    const auto& control = link_->control();
    if (!control) {
      state_ = ActorState::kWaitLearner;
      if (core::SecondsSince(last_wait_log_) > 5) {
        log_->info("waiting for the learner (no run control on {} yet)",
                   wire::TopicName(link_->run_name(), wire::Topic::kControl));
        last_wait_log_ = core::SteadyClock::now();
      }
      Wait(0.2);
      continue;
    }
    if (control->phase == wire::Command::kStop) {
      log_->info("the learner stopped the run: flushing");
      return Flush();
    }
    LAW_RETURN_IF_ERROR(TakeSent());
    LAW_RETURN_IF_ERROR(link_->Resend(outbox_, cfg_.resend_seconds));
    LAW_RETURN_IF_ERROR(ApplyWeights());  // between steps, never mid-batch
    if (!have_weights_) {
      state_ = ActorState::kWaitWeights;
      Wait(0.2);
      continue;
    }
    LAW_RETURN_IF_ERROR(Collect());
  }
}

}  // namespace law::actor
