// law-learner: the central process of the service. It runs the DAgger
// schedule over DDS: publishes the weights and the run control, ingests the
// actors' trajectories (validate, dedup by (actor, run, seq), append to the
// durable store, ack), trains after each iteration's update_size new episodes,
// checkpoints, and publishes the next weights; at the end it publishes stop.
// Status at 1 Hz on DDS and as JSON lines in RUN/metrics/learner.jsonl.
#pragma once

#include <string>

#include "common/config/train_config.h"
#include "common/core/status.h"

namespace law::learner {

struct LearnerOptions {
  std::string run_dir;
  bool resume = false;
  std::string run_name;      // DDS topic prefix ("" = the run directory's name)
  int domain = -1;           // DDS domain (-1 = the configuration's default)
  std::string metrics_bind;  // "HOST:PORT" of the Prometheus endpoint ("" = none)
  std::string self_exe;      // this binary's path (law-metrics-exporter is beside it)
};

// Runs until the schedule is done (0) or a signal stops it (the run can be
// resumed); errors are returned, never thrown.
core::Status RunLearner(const config::TrainConfig& config, const LearnerOptions& options);

}  // namespace law::learner
