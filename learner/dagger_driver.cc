#include "learner/dagger_driver.h"

#include <chrono>
#include <cmath>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/core/clock.h"
#include "common/core/crash_point.h"
#include "common/core/log.h"
#include "common/core/process.h"

namespace law::learner {

using core::Status;

std::string IterationLog::ToJson() const {
  auto finite = [](double v) { return std::isfinite(v) ? v : 0.0; };
  return nlohmann::json{
      {"iteration", iteration},
      {"beta", beta},
      {"supervision", supervision},
      {"collected", collect.collected},
      {"collected_success",
       collect.collected ? static_cast<double>(collect.successes) / static_cast<double>(collect.collected) : 0.0},
      {"dataset", dataset},
      {"trained_records", train.records},
      {"excluded_stale", train.excluded},
      {"skipped_records", train.skipped_records},
      {"skipped_updates", train.skipped_updates},
      {"weights_restored", weights_restored},
      {"lr", train.lr},
      {"loss", finite(train.loss)},
      {"accuracy", finite(train.accuracy)},
      {"last_epoch_loss", finite(train.last_epoch_loss)},
      {"last_epoch_accuracy", finite(train.last_epoch_accuracy)},
      {"grad_norm_mean", finite(train.grad_norm_mean)},
      {"grad_norm_p99", finite(train.grad_norm_p99)},
      {"grad_norm_max", finite(train.grad_norm_max)},
      {"clipped_updates", train.clipped},
      {"train_samples", train.samples},
      {"feature_cache_hits", train.cache_hits},
      {"feature_cache_records", train.cache_records},
      {"feature_cache_bytes", train.cache_bytes},
      {"collect_seconds", collect.collect_seconds},
      {"drain_seconds", collect.drain_seconds},
      {"train_seconds", train_seconds},
      {"train_threads", train_threads},
      {"checkpoint_seconds", checkpoint_seconds},
      {"checkpoint_attempts", checkpoint_attempts},
      {"policy_version", policy_version}}
      .dump();
}

DaggerDriver::DaggerDriver(const config::TrainConfig& config, const RunDir& run_dir, store::TrajectoryStore& store,
                           policy::Policy& policy, Checkpointer& checkpointer, store::Checkpoint state)
    : cfg_(config),
      run_dir_(run_dir),
      store_(store),
      policy_(policy),
      checkpointer_(checkpointer),
      schedule_(config),
      trainer_(policy, config),
      state_(std::move(state)),
      accuracy_(state_.iteration_loss.size(), NAN) {  // not kept across a resume
  SyncAtomics();
}

void DaggerDriver::SyncAtomics() {
  iteration_ = static_cast<int>(state_.iteration);
  policy_version_ = state_.policy_version;
  trained_records_ = state_.trained_records;
}

Status DaggerDriver::Run(IterationHooks& hooks) {
  stopped_ = false;
  for (int it = static_cast<int>(state_.iteration); !schedule_.Finished(it); ++it) {
    LAW_RETURN_IF_ERROR(RunIteration(it, hooks));
    if (stopped_) return Status::Ok();
  }
  return Status::Ok();
}

Status DaggerDriver::SaveWithRetry(IterationLog* log) {
  const auto t0 = core::SteadyClock::now();
  auto logged = core::SteadyClock::time_point{};
  for (;;) {
    ++log->checkpoint_attempts;
    Status st = core::FailPoint("checkpoint.save")
                    ? Status::IoError("{}: checkpoint write failed (injected by LAW_FAIL_AT)", checkpointer_.dir())
                    : checkpointer_.Save(state_);
    if (st.ok()) break;
    if (core::StopRequested()) return st;
    // A checkpoint that cannot be written (a full disk) is retried, not given
    // up: the iteration's training is in it.
    if (core::SecondsSince(logged) > 30) {
      core::Logger("learner")->error(
          "checkpoint {} not written: {}. Retrying every {} s (logged every 30 s while it lasts)", state_.iteration,
          st.ToString(), cfg_.checkpoint_retry_seconds);
      logged = core::SteadyClock::now();
    }
    const auto until = core::SteadyClock::now() + std::chrono::duration<double>(cfg_.checkpoint_retry_seconds);
    while (core::SteadyClock::now() < until && !core::StopRequested())
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (log->checkpoint_attempts > 1)
    core::Logger("learner")->info("checkpoint {} written after {} attempts", state_.iteration,
                                  log->checkpoint_attempts);
  log->checkpoint_seconds = core::SecondsSince(t0);
  return Status::Ok();
}

Status DaggerDriver::RunIteration(int it, IterationHooks& hooks) {
  auto logger = core::Logger("learner");
  IterationLog log;
  log.iteration = it;
  log.beta = schedule_.Beta(it);
  log.supervision = schedule_.Supervision(it);
  bool stopped = false;
  LAW_ASSIGN_OR_RETURN(log.collect, hooks.Collect({it, log.beta, log.supervision, state_.policy_version,
                                                   schedule_.UpdateSize(it), schedule_.FirstDraw(it)},
                                                  &stopped));
  if (stopped) {
    stopped_ = true;
    return Status::Ok();
  }
  // Train over the aggregate.
  const size_t n = store_.size();
  log.dataset = n;
  const std::vector<uint8_t> exclude = hooks.BeginTraining(it, n);
  // The weights to come back to if training leaves non-finite ones.
  const std::string weights_before = policy_.ExportWeights(), optimizer_before = policy_.ExportOptimizer();
  const auto t0 = core::SteadyClock::now();
  uint64_t samples = 0;
  trainer_.OnStep([&](const policy::TrainStats& st) {
    if (!st.skipped) samples += static_cast<uint64_t>(st.steps);
    hooks.OnTrainStep(st, static_cast<double>(samples) / std::max(1e-6, core::SecondsSince(t0)));
  });
  // Training has the cores (sync: the actors are paused; `law train`: the
  // collector is idle); acting, between iterations, runs on one.
  const int threads =
      cfg_.train_threads > 0 ? cfg_.train_threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  policy::SetComputeThreads(threads);
  auto trained = trainer_.TrainIteration(store_, it, exclude.empty() ? nullptr : &exclude, schedule_.Epochs(it));
  policy::SetComputeThreads(1);
  LAW_ASSIGN_OR_RETURN(log.train, std::move(trained));
  log.train_threads = threads;
  log.train_seconds = core::SecondsSince(t0);
  if (Status finite = policy_.CheckFinite(); !finite.ok()) {
    logger->error(
        "iteration {}: training left weights that are not finite ({}); they are not checkpointed or published: "
        "the weights and optimizer from before the iteration are kept",
        it, finite.ToString());
    LAW_RETURN_IF_ERROR(policy_.ImportWeights(weights_before).WithContext("restoring the weights"));
    LAW_RETURN_IF_ERROR(policy_.ImportOptimizer(optimizer_before).WithContext("restoring the optimizer"));
    log.weights_restored = true;
  }
  RecordIteration(state_, it, log.beta, n, log.train, store_, cfg_, policy_);
  state_.collected_steps += log.collect.steps;
  LAW_RETURN_IF_ERROR(SaveWithRetry(&log));
  log.policy_version = state_.policy_version;
  SyncAtomics();
  logs_.push_back(log);
  if (auto st = run_dir_.AppendLog(log.ToJson()); !st.ok())
    logger->warn("train log line of iteration {} not written (the checkpoint has it): {}", it, st.ToString());
  logger->info(
      "iteration {}: trained on {} trajectories ({} excluded as stale, {} left out as unusable), loss {:.4f}, "
      "accuracy {:.3f}, {:.0f} samples/s, {:.1f} s; checkpoint {}",
      it, log.train.records, log.train.excluded, log.train.skipped_records, log.train.loss, log.train.accuracy,
      static_cast<double>(log.train.samples) / std::max(1e-6, log.train_seconds), log.train_seconds, state_.iteration);
  accuracy_.push_back(log.train.accuracy);
  if (auto st = run_dir_.PlotTraining(state_.iteration_loss, accuracy_); !st.ok())
    logger->warn("training plot not written: {}", st.ToString());
  return hooks.Publish(state_);
}

}  // namespace law::learner
