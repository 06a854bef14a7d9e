// An experiment's summary.json (schema in docs/ARCHITECTURE.md, "Experiment
// report") as one struct, the only form the tools read and write it in:
// `law experiment-summary` makes it from an experiment directory (WriteSummary),
// `law experiment-pack` rewrites it for the pack (experiment_pack.h), and
// LoadExperiment (experiment.h) reads it and every file it names.
//
// Paths in it are relative to the file's directory unless absolute. Numbers a
// file may lack are NaN (written as null), iterations -1, strings empty.
#pragma once

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "common/core/status.h"

namespace law::tools::experiment {

struct Summary {
  struct EvalEntry {
    std::string checkpoint;
    int64_t iteration = 0;
    std::string split;  // empty in a selection's list (its owner names the split)
    std::string results;
  };
  struct Selection {
    std::string split;
    int64_t episodes = 0;
    std::vector<EvalEntry> evals;
    int64_t selected_iteration = -1;  // -1: none chosen
  };
  struct RunEntry {
    std::string name, dataset, supervision;
    int64_t seed = 0;
    std::string run_dir;
    double wall_s = NAN, eval_wall_s = NAN;
    std::string metrics;  // the run's metrics file; empty: look in the run dir
    std::vector<EvalEntry> evals;
    std::optional<Selection> selection;
    std::string made_by;  // a pack's: the start of the call that made the run
  };
  struct OracleEntry {
    std::string oracle, split, results;
  };
  struct DatasetEntry {
    std::string name, dir;
    std::string data_dir;          // the splits and scenes, when not in dir (a pack's)
    std::optional<bool> r2r_like;  // absent: the name says it
    std::string gen_command, description, generation;
    double pretrain_wall_s = NAN;
    std::vector<std::pair<std::string, std::string>> stats;  // split -> stats file, in the file's order
    // The oracles' STOP radius and look-ahead; absent (NaN): made at 0.5 m and 0.5 m.
    double oracle_stop_radius = NAN, oracle_lookahead = NAN;
    std::vector<OracleEntry> oracles;
  };
  // One call of the experiment script whose runs a pack holds.
  struct Call {
    std::string started;
    double wall_s = 0;
    std::string commit;
    std::vector<std::string> commands;
  };

  std::string experiment, preset, commit, started;
  double wall_s = NAN;
  int64_t host_cores = -1;
  std::string host_cpu;
  std::vector<std::string> commands;
  std::string config;
  std::vector<DatasetEntry> datasets;
  std::vector<RunEntry> runs;
  std::string preregistration, test_looks, positions;
  std::vector<Call> calls;  // a pack's; empty in an experiment directory's
  std::string derived;
};

// summary.json checked field by field (types, required fields), each error naming
// the file and the field ("summary.json: runs[2].seed: expected an integer, got
// \"one\""); `named_by` says who named the file, for the error when it cannot be
// read. The files it names are not opened (LoadExperiment does).
core::Result<Summary> ReadSummary(const std::string& path, const std::string& named_by = "");
// Written atomically as JSON with one space of indent, fields in the schema's order.
core::Status WriteSummaryFile(const std::string& path, const Summary& s);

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
// preregistration.json, test_looks.jsonl) for what summary.json says.
// An error names the file it could not read.
core::Result<Summary> ScanExperiment(const SummaryCall& call);
// ScanExperiment, written to OUT/summary.json.
core::Status WriteSummary(const SummaryCall& call);

}  // namespace law::tools::experiment
