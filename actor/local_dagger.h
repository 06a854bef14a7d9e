// `law train`: DAgger in one process, the single-process composition of the
// service's parts: the learner's RunDir, Checkpointer, DaggerSchedule and
// Trainer, and the actor's Collector stepping its VecEnv. Per iteration the
// collector gathers update_size episodes with beta = p^i, each appended durably
// to the store; the trainer makes `epochs` passes over everything stored; a
// checkpoint is written. A run resumes from its newest valid checkpoint and an
// interrupted iteration collects only the draws it has not stored yet, so a
// killed-and-resumed run stores the same episodes per iteration as one that
// was never killed.
#pragma once

#include <functional>
#include <string>

#include "learner/train_config.h"

namespace law::actor {

struct IterationReport {
  int iteration = 0;
  double beta = 1;
  std::string supervision;
  int collected = 0;             // new episodes this iteration (after a resume: the remainder)
  size_t dataset = 0;            // episodes in the store after collection
  double collected_success = 0;  // SR of the collected episodes (as acted, beta-mixed)
  double loss = 0;               // mean training loss over the iteration's batches
  double accuracy = 0;
  double collect_seconds = 0, train_seconds = 0;
};

struct LocalRunOptions {
  std::string run_dir;
  bool resume = false;
  std::function<void(const IterationReport&)> on_iteration;  // after each checkpoint
};

struct RunSummary {
  int iterations_done = 0;
  size_t dataset = 0;
  int start_iteration = 0;  // where this invocation began (after a resume)
};

core::Result<RunSummary> RunLocalDagger(const learner::TrainConfig& config, const LocalRunOptions& options);

}  // namespace law::actor
