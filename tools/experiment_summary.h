// An experiment directory's summary.json, written from what the directory holds
// (`law experiment-summary`; the experiment script calls it last): what was run,
// where every file is, and the call's facts (preset, commits, wall time, host).
// LoadExperiment (experiment.h) reads it.
#pragma once

#include <string>
#include <vector>

#include "common/core/status.h"

namespace law::tools::experiment {

struct SummaryCall {
  std::string out;  // the experiment directory
  std::string preset;
  std::string commit;   // the commits that made its files ("a, then b")
  std::string started;  // when the first call started
  double wall_s = 0;
  std::string command;  // this call's (used when OUT/commands is missing)
  std::string gen;      // law dataset gen's size flags, as one string
  int select = 0;       // val_seen episodes that chose each run's checkpoint
  struct RunId {
    std::string dataset, supervision;
    int seed = 0;
  };
  std::vector<RunId> runs;
};

// Scans call.out (datasets/NAME/generation.json, stats-*.json, oracle-*.json,
// pretrain_wall_s, oracle-settings; runs/DS-SUP-sSEED/eval/ckpt-*/SPLIT.json,
// select/ckpt-*.json, selected_iteration, train_wall_s, eval_wall_s; commands,
// preregistration.json, test_looks.jsonl) and writes OUT/summary.json
// atomically. An error names the file it could not read.
core::Status WriteSummary(const SummaryCall& call);

}  // namespace law::tools::experiment
