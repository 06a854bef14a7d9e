// The DAgger loop in one process: in-process collectors gather update_size
// episodes per iteration (beta = p^i: iteration 0 is teacher forcing), every
// trajectory is appended durably to the store, the policy trains `epochs` passes
// over everything collected so far, and a checkpoint is written. A run resumes
// from its newest valid checkpoint; trajectories stored after that checkpoint
// count towards the interrupted iteration, so nothing collected is lost and a
// killed-and-resumed run ends with the same iteration count and dataset size.
#pragma once

#include <functional>
#include <string>

#include "learner/train_config.h"

namespace law::learner {

struct IterationReport {
  int iteration = 0;
  double beta = 1;
  std::string supervision;
  int collected = 0;           // new episodes this iteration (after a resume: the remainder)
  size_t dataset = 0;          // episodes in the store after collection
  double collected_success = 0;  // SR of the collected episodes (as acted, beta-mixed)
  double loss = 0;             // mean training loss over the iteration's batches
  double accuracy = 0;
  double collect_seconds = 0, train_seconds = 0;
};

struct RunOptions {
  std::string run_dir;
  bool resume = false;
  std::function<void(const IterationReport&)> on_iteration;  // after each checkpoint
};

struct RunSummary {
  int iterations_done = 0;
  size_t dataset = 0;
  int start_iteration = 0;  // where this invocation began (after a resume)
};

core::Result<RunSummary> RunDagger(const TrainConfig& config, const RunOptions& options);

}  // namespace law::learner
