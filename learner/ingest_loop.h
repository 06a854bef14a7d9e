// The learner's ingest thread and the state it shares with the schedule. The
// thread waits on its ActorChannel (DDS, or a test's in-memory one) and hands
// every sample to its part:
// trajectories (taken in place) to the Ingestor, whose acks it publishes;
// actor status to the ActorRegistry; evaluation results, checked, to
// RUN/eval.jsonl. Each sample is checked first (common/wire/contract.h) and each handler is
// a boundary: what it throws refuses that sample; what escapes the thread's
// loop ends the run with that error (Error()), never std::terminate.
//
// Everything the schedule reads of it goes through Locked() or WaitFor(),
// under the one mutex that guards LearnerState (clang's thread-safety
// analysis checks that in the clang build).
#pragma once

#include <atomic>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <thread>

#include "common/config/train_config.h"
#include "common/core/mutex.h"
#include "learner/actor_channel.h"
#include "learner/actor_registry.h"
#include "learner/ingestor.h"
#include "learner/run_dir.h"
#include "learner/schedule.h"

namespace law::learner {

// What the ingest thread and the schedule share.
struct LearnerState {
  std::unique_ptr<Ingestor> ingest;
  ActorRegistry registry;
  int iteration = 0;
  wire::LearnerPhase phase = wire::LearnerPhase::kCollect;
  size_t snapshot = 0;        // records the running training pass covers
  bool async_paused = false;  // async: the next iteration's episodes are in while training runs
  core::Status error;         // the thread's, or a DDS call's: ends the run
};

class IngestLoop {
 public:
  // Reads the actors through `channel`; `version` says the newest weights
  // version (the driver's). Acks every actor the ingestor's ledger knows, then
  // starts the thread.
  static core::Result<std::unique_ptr<IngestLoop>> Start(std::unique_ptr<ActorChannel> channel, const RunDir& rd,
                                                         const config::TrainConfig& cfg,
                                                         const store::TrajectoryStore& store,
                                                         std::unique_ptr<Ingestor> ingest,
                                                         std::function<uint64_t()> version);
  ~IngestLoop();

  // Runs f(state) under the lock and returns what it returns.
  template <class F>
  auto Locked(F&& f) LAW_EXCLUDES(mu_) {
    core::MutexLock lock(mu_);
    return f(state_);
  }
  // Waits (woken by the thread after each round of samples) until done(state)
  // holds, `timeout_s` passes (< 0: none) or a stop is requested or the
  // thread failed (false); logs what it waits for every 10 s.
  bool WaitFor(const std::function<bool(const LearnerState&)>& done, double timeout_s, const std::string& what)
      LAW_EXCLUDES(mu_);

 private:
  IngestLoop(std::unique_ptr<ActorChannel> channel, const RunDir& rd, const config::TrainConfig& cfg,
             const store::TrajectoryStore& store, std::function<uint64_t()> version);
  void Loop();
  void Once() LAW_EXCLUDES(mu_);

  // Constant after Start.
  std::unique_ptr<ActorChannel> channel_;
  const RunDir& rd_;
  const config::TrainConfig cfg_;
  const DaggerSchedule schedule_;
  const store::TrajectoryStore& store_;
  std::function<uint64_t()> version_;
  std::shared_ptr<spdlog::logger> log_;

  core::Mutex mu_;
  core::CondVar cv_;  // a round of samples was taken
  LearnerState state_ LAW_GUARDED_BY(mu_);

  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: starts after every member above is built
};

}  // namespace law::learner
