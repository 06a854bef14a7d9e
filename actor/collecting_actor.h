// The collecting actor: waits for the learner's run control and weights,
// steps its Collector (K simulators over a VecEnv) with the iteration's beta
// and supervision, and sends every finished trajectory (encoded and written on
// its Sender's thread), keeping it in its Outbox until the learner acks it. New
// weights are swapped in between steps. Sync mode: on pause it finishes its
// running episodes, sends them, and reports paused; async: it goes on with the
// weights it has. SIGTERM or the learner's stop: running episodes finish, the
// outbox is flushed, it returns Ok.
#pragma once

#include <memory>

#include "actor/collector.h"
#include "actor/learner_channel.h"
#include "actor/outbox.h"
#include "actor/sender.h"
#include "actor/service.h"
#include "common/config/train_config.h"
#include "common/core/log.h"

namespace law::actor {

class CollectingActor {
 public:
  CollectingActor(const config::TrainConfig& config, const ActorOptions& options, std::unique_ptr<LearnerChannel> link,
                  eval::SplitWorlds split, std::shared_ptr<spdlog::logger> log);
  core::Status Run();

 private:
  core::Status ApplyWeights();
  core::Status Collect();
  core::Status StepAndSend();
  core::Status Flush();
  core::Status TakeSent();  // the sender's finished writes into the outbox
  void Tick(bool now = false);
  void Wait(double seconds) { waiting_ += link_->Wait(seconds); }

  const config::TrainConfig cfg_;
  const ActorOptions opt_;
  std::unique_ptr<LearnerChannel> link_;
  eval::SplitWorlds split_;
  std::shared_ptr<spdlog::logger> log_;

  Outbox outbox_;
  Sender sender_;
  std::unique_ptr<policy::ActingPolicy> policy_;
  std::unique_ptr<Collector> collector_;
  Weights applied_;
  bool have_weights_ = false;
  int plan_iteration_ = -1;  // the iteration the collector's plan is for (-1: none yet)
  wire::ActorState state_ = wire::ActorState::kWaitLearner;
  uint64_t steps_ = 0, episodes_ = 0;
  double waiting_ = 0;  // seconds spent waiting (no learner, weights, paused, back-pressure)

  // The status interval.
  TimePoint tick_ = core::SteadyClock::now(), last_wait_log_ = core::SteadyClock::now();
  uint64_t tick_steps_ = 0;
  CollectorTimes tick_times_;
  double tick_waiting_ = 0;
};

}  // namespace law::actor
