#include "actor/eval_actor.h"

#include <future>
#include <map>
#include <thread>

#include "actor/policy_eval.h"
#include "common/core/process.h"
#include "common/wire/topics.h"

namespace law::actor {

using core::Result;
using core::Status;
using wire::ActorState;

EvaluationActor::EvaluationActor(const config::TrainConfig& config, const ActorOptions& options,
                                 std::unique_ptr<LearnerChannel> link, eval::SplitWorlds split,
                                 std::shared_ptr<spdlog::logger> log)
    : cfg_(config), opt_(options), link_(std::move(link)), split_(std::move(split)), log_(std::move(log)) {
  if (opt_.eval_episodes > 0 && static_cast<size_t>(opt_.eval_episodes) < split_.split.data.episodes.size())
    split_.split.data.episodes.resize(opt_.eval_episodes);  // the split's first N: the same ones every version
}

void EvaluationActor::Report(ActorState state, uint64_t version) {
  if (core::SecondsSince(tick_) < wire::kStatusPeriodSeconds && state != ActorState::kStopped) return;
  ActorReport r;
  r.state = state;
  r.policy_version = version;
  link_->Report(r, nullptr);
  tick_ = core::SteadyClock::now();
}

Status EvaluationActor::Run() {
  log_->info("evaluating on run '{}' ({} episodes of {}/{}); waiting for the learner on {}", link_->run_name(),
             split_.split.data.episodes.size(), cfg_.dataset_dir, opt_.eval_split,
             wire::TopicName(link_->run_name(), wire::Topic::kControl));
  // One version at a time, on a worker thread so that status keeps flowing.
  std::future<Result<metrics::MetricMeans>> job;
  std::optional<Weights> current;  // the newest weights taken
  uint64_t job_version = 0, last_done = 0;
  bool any_done = false;
  ActorState state = ActorState::kWaitLearner;
  while (true) {
    LAW_RETURN_IF_ERROR(link_->Poll(nullptr));
    Report(state, current ? current->version : 0);
    if (job.valid() && job.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
      auto r = job.get();
      if (!r.ok()) return r.status().WithContext(fmt::format("evaluating weights {}", job_version));
      if (!link_->control())  // weights are taken only once a control announces them: a control is here
        return Status::Internal("an evaluation finished with no run control");
      EvalReport e;
      e.run_id = link_->control()->run_id;
      e.policy_version = job_version;
      e.split = opt_.eval_split;
      e.means = *r;
      LAW_RETURN_IF_ERROR(link_->PublishEval(e));
      log_->info("weights {} on {} ({} episodes): SR {:.3f} SPL {:.3f} nDTW {:.3f}", job_version, e.split,
                 e.means.episodes, e.means.success, e.means.spl, e.means.ndtw);
      last_done = job_version;
      any_done = true;
    }
    const bool busy = job.valid();
    if (!busy && link_->has_pending_weights()) current = link_->TakePendingWeights();
    const bool stop = core::StopRequested() || (link_->control() && link_->control()->phase == wire::Command::kStop);
    if (!busy && current && current->version >= 1 && (!any_done || current->version > last_done)) {
      state = ActorState::kEvaluating;
      // The actor's own policy config; the embeddings and encoders are part of the weights.
      LAW_ASSIGN_OR_RETURN(std::unique_ptr<policy::ActingPolicy> p, policy::Policy::Create(cfg_.policy.ForImport(), 0));
      LAW_RETURN_IF_ERROR(p->ImportWeights(current->state).WithContext(fmt::format("weights {}", current->version)));
      job_version = current->version;
      job =
          std::async(std::launch::async,
                     [this, p = std::shared_ptr<policy::ActingPolicy>(std::move(p))]() -> Result<metrics::MetricMeans> {
                       try {
                         PolicyEvalOptions eo;
                         eo.envs = cfg_.envs;
                         eo.max_steps = cfg_.max_steps;
                         eo.progress = false;
                         LAW_ASSIGN_OR_RETURN(auto results, EvaluatePolicy(split_, *p, eo));
                         return eval::Summarize(results).means;
                       } catch (const std::exception& e) {
                         return Status::Internal("evaluation thread: {}", e.what());
                       }
                     });
      continue;
    }
    if (!busy) {
      state = link_->control() ? ActorState::kPaused : ActorState::kWaitLearner;
      // Done when stopped and the newest weights are evaluated.
      if (stop && !link_->has_pending_weights()) break;
    } else if (core::StopRequested()) {
      break;  // a signal does not wait for a running evaluation to finish
    }
    link_->Wait(0.2);
  }
  if (job.valid()) job.wait();
  Report(ActorState::kStopped, current ? current->version : 0);
  return Status::Ok();
}

}  // namespace law::actor
