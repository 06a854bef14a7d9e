// `law train`: DAgger in one process, the single-process composition of the
// service's parts: the learner's RunDir, Checkpointer and DaggerDriver, and
// the actor's Collector stepping its VecEnv in place of actors over DDS. Per
// iteration the collector gathers update_size episodes with beta = p^i, each
// appended durably to the store; the driver trains, checkpoints and logs
// exactly as law-learner does (one loop, one train_log.jsonl schema). A run
// resumes from its newest valid checkpoint and an interrupted iteration
// collects only the draws it has not stored yet, so a killed-and-resumed run
// stores the same episodes per iteration as one that was never killed. The run
// opens as law-learner's does (learner::OpenRun): service.device and
// service.store_direct_io apply.
#pragma once

#include <functional>
#include <string>

#include "common/config/train_config.h"
#include "learner/dagger_driver.h"

namespace law::tools {

struct LocalRunOptions {
  std::string run_dir;
  bool resume = false;
  std::function<void(const learner::IterationLog&)> on_iteration;  // after each checkpoint
};

struct RunSummary {
  int iterations_done = 0;
  size_t dataset = 0;
  int start_iteration = 0;  // where this invocation began (after a resume)
  bool direct_io = false;   // the store appended with O_DIRECT (service.store_direct_io, where the FS takes it)
};

core::Result<RunSummary> RunLocalDagger(const config::TrainConfig& config, const LocalRunOptions& options);

}  // namespace law::tools
