#include "actor/service.h"

#include "actor/collecting_actor.h"
#include "actor/eval_actor.h"
#include "actor/learner_link.h"
#include "common/policy/policy.h"

namespace law::actor {

core::Status RunActor(const config::TrainConfig& config, const ActorOptions& options) {
  const bool eval_actor = !options.eval_split.empty();
  auto log = core::Logger(fmt::format("{}-{}", eval_actor ? "eval" : "actor", options.actor_id));
  const std::string split = eval_actor ? options.eval_split : config.split;
  LAW_ASSIGN_OR_RETURN(eval::SplitWorlds worlds, eval::OpenSplit(config.dataset_dir, split, config.scenes_dir));
  // One compute thread for the policy: an actor's parallelism is its simulators
  // (and other actors); LibTorch would otherwise take every core of the host.
  policy::SetComputeThreads(1);
  LAW_ASSIGN_OR_RETURN(auto link, LearnerLink::Open(options, eval_actor, config.policy, log));
  if (eval_actor) return EvaluationActor(config, options, std::move(link), std::move(worlds), log).Run();
  return CollectingActor(config, options, std::move(link), std::move(worlds), log).Run();
}

}  // namespace law::actor
