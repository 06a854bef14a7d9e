// The DAgger iteration loop, once, for both ways of running it: `law train`
// (collectors in the same process) and law-learner (actors over DDS). Each
// iteration of the schedule that is not checkpointed yet:
//
//   collect  the hooks' Collect returns once the iteration's update_size
//            episodes are durable in the store (the caller's way);
//   train    `epochs` passes over the store (Trainer), the records the hooks
//            exclude left out;
//   guard    weights that are not finite after training are never kept: the
//            weights and optimizer from before the iteration come back, and
//            one error says so;
//   save     the checkpoint, retried every checkpoints.retry_seconds until it
//            is written or a stop is requested (a full disk: the iteration's
//            training is in it);
//   log      one train_log.jsonl line (the schema in docs/ARCHITECTURE.md);
//   publish  the hooks' Publish with the checkpointed state (the service
//            broadcasts the weights; `law train` has nobody to tell).
//
// Thread safety: Run() on one thread; the accessors marked thread-safe may be
// called from any thread meanwhile (the service's metrics).
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "common/config/train_config.h"
#include "common/policy/policy.h"
#include "common/store/checkpoint.h"
#include "common/store/trajectory_store.h"
#include "learner/checkpointer.h"
#include "learner/run_dir.h"
#include "learner/schedule.h"
#include "learner/trainer.h"

namespace law::learner {

// What collecting an iteration did.
struct CollectReport {
  uint64_t collected = 0;  // new episodes of this iteration (after a resume: the rest)
  uint64_t successes = 0;  // of those, the ones that ended in success (as acted, beta-mixed)
  uint64_t steps = 0;      // their labelled steps
  double collect_seconds = 0;
  double drain_seconds = 0;  // sync service: waiting for the actors to pause after the target was reached
};

// The iteration about to collect.
struct IterationStart {
  int iteration = 0;
  double beta = 1;
  std::string supervision;
  uint64_t policy_version = 0;  // the weights it collects with
  int episodes = 0;             // new episodes it collects
  uint64_t first_draw = 0;      // `law train`: where its draws start (the draws of the iterations before)
};

class IterationHooks {
 public:
  virtual ~IterationHooks() = default;
  // Returns once the iteration's episodes are durable in the store, or with
  // *stopped = true when a stop was requested meanwhile.
  virtual core::Result<CollectReport> Collect(const IterationStart& it, bool* stopped) = 0;
  // Called when training of iteration `it` begins on records [0, n): which of
  // them to leave out (1 = exclude; shorter than n = the rest included).
  virtual std::vector<uint8_t> BeginTraining(int it, size_t n) { return {}; }
  // Every training step (from the driver's thread).
  virtual void OnTrainStep(const policy::TrainStats&, double samples_per_s) {}
  // The iteration is checkpointed in `state`: its weights are the new version.
  virtual core::Status Publish(const store::Checkpoint& state) { return core::Status::Ok(); }
};

// One train_log.jsonl line.
struct IterationLog {
  int iteration = 0;
  double beta = 1;
  std::string supervision;
  CollectReport collect;
  size_t dataset = 0;  // records in the store when training began
  TrainReport train;
  double train_seconds = 0, checkpoint_seconds = 0;
  int train_threads = 1;
  int checkpoint_attempts = 0;
  bool weights_restored = false;  // training left non-finite weights: the previous ones were kept
  uint64_t policy_version = 0;
  std::string ToJson() const;
};

class DaggerDriver {
 public:
  // `state` is where the run stands (learner::StartState).
  DaggerDriver(const config::TrainConfig& config, const RunDir& run_dir, store::TrajectoryStore& store,
               policy::Policy& policy, Checkpointer& checkpointer, store::Checkpoint state);

  // Runs every remaining iteration of the schedule. Returns Ok when the
  // schedule is done or a stop was requested (stopped() tells which); errors
  // (a store that cannot be read, a checkpoint that cannot be written when a
  // stop is requested) are returned.
  core::Status Run(IterationHooks& hooks);
  bool stopped() const { return stopped_; }

  // The run's state (the driver's thread, or after Run()).
  const store::Checkpoint& state() const { return state_; }
  const std::vector<IterationLog>& iterations() const { return logs_; }

  // Thread-safe.
  int iteration() const { return iteration_.load(); }
  uint64_t policy_version() const { return policy_version_.load(); }
  uint64_t trained_records() const { return trained_records_.load(); }

 private:
  core::Status RunIteration(int it, IterationHooks& hooks);
  core::Status SaveWithRetry(IterationLog* log);
  void SyncAtomics();

  const config::TrainConfig cfg_;
  const RunDir& run_dir_;
  store::TrajectoryStore& store_;
  policy::Policy& policy_;
  Checkpointer& checkpointer_;
  DaggerSchedule schedule_;
  Trainer trainer_;
  store::Checkpoint state_;
  std::vector<IterationLog> logs_;
  std::vector<double> accuracy_;  // per iteration of this process (the training plot)
  bool stopped_ = false;
  std::atomic<int> iteration_{0};
  std::atomic<uint64_t> policy_version_{0}, trained_records_{0};
};

}  // namespace law::learner
