// Checkpoints of a run (RUN/checkpoints/ckpt-NNNNNN.law): each written
// atomically, the newest `keep` kept; on resume the newest that verifies is
// used and every damaged one passed over is logged once.
#pragma once

#include <string>
#include <vector>

#include "common/config/train_config.h"
#include "common/policy/policy.h"
#include "common/store/checkpoint.h"
#include "common/store/trajectory_store.h"
#include "learner/run_dir.h"
#include "learner/trainer.h"

namespace law::learner {

class Checkpointer {
 public:
  Checkpointer(std::string dir, int keep) : dir_(std::move(dir)), keep_(keep) {}
  core::Status Save(const store::Checkpoint& c);
  // NotFound when the directory holds no valid checkpoint.
  core::Result<store::Checkpoint> LoadLatest();
  // Damaged checkpoints the last LoadLatest passed over (their errors).
  const std::vector<std::string>& skipped() const { return skipped_; }
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  int keep_;
  std::vector<std::string> skipped_;
};

// The run's state to go on from: fresh (seed and run id), or with `resume` the
// newest valid checkpoint (none: fresh), refused if it belongs to another run
// or records more trajectories than `store` holds; its weights and optimizer
// are loaded into `policy`. `law train` and law-learner both start here.
core::Result<store::Checkpoint> StartState(Checkpointer& checkpointer, uint64_t run_id, uint64_t seed, bool resume,
                                           policy::Policy& policy, const store::TrajectoryStore& store);

// A run killed between an iteration's checkpoint and its train_log line lacks
// that line: after a resume from `state`, appends it from the checkpoint
// (iteration, beta, loss, counters; marked "from_checkpoint") if missing.
core::Status CompleteTrainLog(const RunDir& run_dir, const store::Checkpoint& state);

// `state` after iteration `it` (at `beta`) trained on records [0, trained) of
// `store`: the counters, the next weights version and the store size it is
// published at, the configs, and the weights and optimizer to save.
void RecordIteration(store::Checkpoint& state, int it, double beta, size_t trained, const TrainReport& report,
                     const store::TrajectoryStore& store, const config::TrainConfig& config,
                     const policy::Policy& policy);

}  // namespace law::learner
