// A run directory and everything in it:
//   RUN/run.json            {"run_id": "<16 hex digits>"}: the run's random identity, written once
//   RUN/config.yaml         the configuration of the latest start (snapshot)
//   RUN/trajectories.log    the durable trajectory store
//   RUN/checkpoints/        ckpt-NNNNNN.law
//   RUN/train_log.jsonl     one JSON object per completed iteration (IterationLog::ToJson)
//   RUN/training.png        loss and accuracy per iteration
// and, written by the service's processes and scripts:
//   RUN/eval.jsonl          one line per evaluated weights version (the evaluation actor's)
//   RUN/metrics/*.jsonl     one line per second per process (learner.jsonl, actor-<id>.jsonl)
//   RUN/logs/               the processes' logs (deploy/run-local.sh, launch.sh)
//   RUN/security/           DDS Security identities (deploy/security/make-identities.sh)
//   RUN/plots/              law plot-run's pictures
// Every write is checked; a failure is a Status naming the file.
#pragma once

#include <string>
#include <vector>

#include "common/core/status.h"

namespace law::learner {

class RunDir {
 public:
  // Creates the layout. A fresh run (resume false) refuses a directory that
  // already holds one; a resume keeps its run id (or makes one for a run
  // directory that has none yet).
  static core::Result<RunDir> Open(const std::string& path, bool resume);

  const std::string& path() const { return path_; }
  uint64_t run_id() const { return run_id_; }
  std::string store_path() const;
  std::string checkpoints_dir() const;

  core::Status WriteConfig(const std::string& yaml) const;
  // Appends one line (a JSON object) to train_log.jsonl and flushes it to disk.
  core::Status AppendLog(const std::string& json_line) const { return AppendLine("train_log.jsonl", json_line); }
  // The same for any file of the run directory (e.g. eval.jsonl).
  core::Status AppendLine(const std::string& file_name, const std::string& json_line) const;
  core::Status PlotTraining(const std::vector<double>& loss, const std::vector<double>& accuracy) const;

 private:
  std::string path_;
  uint64_t run_id_ = 0;
};

}  // namespace law::learner
