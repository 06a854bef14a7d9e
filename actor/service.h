// law-actor: one collecting process of the service. It waits for the
// learner's run control and weights, steps K simulators (the Collector over a
// VecEnv) with beta-mixing and the supervision's labels, and publishes every
// finished trajectory, keeping it in an outbox until the learner acks it as
// durable (resent after resend_seconds or when a new learner appears; bounded
// in bytes: collection pauses when full). New weights are swapped in between
// steps. Status at 1 Hz on DDS (and as JSON lines when a run dir is given).
// SIGTERM or the learner's stop: running episodes finish, the outbox is
// flushed, exit 0.
//
// With `eval_split` set it is an evaluation actor instead: every new weights
// version runs greedily over that split (or its first eval_episodes episodes)
// and the metrics are published for the learner to log.
#pragma once

#include <cstdint>
#include <string>

#include "common/config/train_config.h"
#include "common/core/status.h"

namespace law::actor {

struct ActorOptions {
  std::string run_dir;  // optional: metrics go to RUN/metrics/actor-<id>.jsonl
  uint32_t actor_id = 0;
  std::string run_name;  // DDS topic prefix ("" = the run directory's name)
  int domain = -1;       // DDS domain (-1 = the configuration's default)
  std::string eval_split;
  int eval_episodes = 0;  // 0 = the whole split
};

core::Status RunActor(const config::TrainConfig& config, const ActorOptions& options);

}  // namespace law::actor
