// The evaluation actor: for every new weights version the learner publishes,
// a greedy run of the policy over its split (or the split's first
// eval_episodes, the same ones every version), batched (EvaluatePolicy), on a
// worker thread so that its status keeps flowing; the metrics go to the
// learner (EvalResult), which logs them in RUN/eval.jsonl. It ends when the
// learner stops the run and the newest version is evaluated, or on a signal.
#pragma once

#include <memory>

#include "actor/learner_channel.h"
#include "actor/service.h"
#include "common/config/train_config.h"
#include "common/core/log.h"
#include "common/eval/evaluator.h"

namespace law::actor {

class EvaluationActor {
 public:
  EvaluationActor(const config::TrainConfig& config, const ActorOptions& options, std::unique_ptr<LearnerChannel> link,
                  eval::SplitWorlds split, std::shared_ptr<spdlog::logger> log);
  core::Status Run();

 private:
  void Report(wire::ActorState state, uint64_t version);

  const config::TrainConfig cfg_;
  const ActorOptions opt_;
  std::unique_ptr<LearnerChannel> link_;
  eval::SplitWorlds split_;
  std::shared_ptr<spdlog::logger> log_;
  TimePoint tick_{};
};

}  // namespace law::actor
