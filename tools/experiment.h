// An experiment as scripts/experiment-law-vs-goal.sh leaves it: summary.json
// and every file it names (schema in docs/ARCHITECTURE.md, "Experiment
// report"), read and validated for `law experiment-report`.
//
// Paths in summary.json are relative to its directory unless absolute. A file
// that summary.json names and that cannot be read, or a field of the wrong type,
// is an error naming the file and the field (e.g. "summary.json: runs[2].seed:
// expected an integer, got \"one\""); the optional parts (stats, oracle results,
// a run's train log and metrics) may be left out of summary.json or the run dir.
#pragma once

#include <cmath>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <unordered_map>
#include <vector>

#include "common/core/status.h"
#include "common/geometry/geometry.h"
#include "common/metrics/metrics.h"
#include "tools/preregistration.h"

namespace law::tools::experiment {

// One episode of a results file (common/eval/results_io.cc).
struct Outcome {
  std::string episode_id;
  metrics::EpisodeMetrics m;  // ne is INFINITY where the file has null
  bool stopped = false;
  bool error = false;                     // the episode could not be run ("error" in the file)
  std::vector<geometry::Vec3> positions;  // only when read with positions
  // The positions are a pack's path_mm: the path nDTW was computed on (each repeat
  // of a position left out), at 1 mm; else every step's position, as law eval wrote it.
  bool path = false;
};

struct Results {
  std::string path;
  std::vector<Outcome> episodes;  // file order
  // The episode with this id, or null.
  const Outcome* Find(const std::string& episode_id) const;
  int errors() const;

  std::unordered_map<std::string, size_t> index;  // episode_id -> position in episodes
};
// Reads what `law eval --out` / `law eval-oracle --out` writes. Positions are
// kept only when asked for (they are most of the file and only the maps need them).
// An episode id that appears twice is an error.
core::Result<Results> LoadResults(const std::string& path, bool with_positions = false);

struct Eval {
  std::string checkpoint;
  int64_t iteration = 0;
  std::string split;
  Results results;
};

struct OracleResults {
  std::string oracle;  // as `law eval-oracle --oracle` names it
  std::string split;
  Results results;
};

// What the collection sustained, from the run's metrics file (the service's
// RUN/metrics/learner.jsonl, or RUN/metrics.jsonl) or else its train log.
struct Throughput {
  std::string source;           // the file the numbers come from; empty when there is none
  double episodes_per_s = NAN;  // mean over the collect phase
  double steps_per_s = NAN;     // environment steps, mean over the collect phase
  int64_t stored = -1;          // trajectories in the store at the last line
  int samples = 0;              // metrics lines (or train log iterations) averaged
};

struct TrainPoint {
  int64_t iteration = 0;
  double loss = NAN;
};

// Where a run's wall time went, from its train log (sums over the iterations)
// and the experiment's eval_wall_s; start-up is the rest of the run's wall time
// (processes starting, the store and checkpoint opened, the actors joining).
struct TimeSplit {
  double collect = 0, wait = 0, train = 0, checkpoint = 0;  // collect_seconds, drain_seconds, ...
  double eval = NAN;                                        // eval_wall_s (law eval, after training)
  bool logged = false;                                      // a train log with those keys
};

struct Run {
  std::string name;
  std::string dataset;
  std::string supervision;  // goal, law-pano, law-step, law-N
  int seed = 0;
  std::string run_dir;
  double wall_s = NAN;
  std::vector<Eval> evals;  // as listed
  // Checkpoint selection: every checkpoint on the first `selection_episodes` of
  // `selection_split`; the reported checkpoint is `selected_iteration` (-1: none
  // chosen, the highest iteration evaluated is the run's).
  std::string selection_split;
  int selection_episodes = 0;
  std::vector<Eval> selection;
  int64_t selected_iteration = -1;
  std::string train_log;          // RUN/train_log.jsonl when it exists
  std::vector<TrainPoint> train;  // its lines with an iteration and a finite loss
  TimeSplit time;
  Throughput throughput;
};

// One split's `law dataset stats --json`.
struct SplitStats {
  std::string path;
  int64_t episodes = -1;
  int64_t ndtw_below_08 = -1;  // -1: the stats were made without --scenes
  int64_t ndtw_counted = -1;   // episodes in the histogram
  double geodesic_mean = NAN;
};

struct Dataset {
  std::string name;
  std::string dir;       // what summary.json says: the dataset, or a compact copy of its statistics
  std::string data_dir;  // the splits and scenes: "data_dir" when given, else dir
  double pretrain_wall_s = NAN;
  std::string gen_command;
  std::string description;
  // R2R-like: summary.json says "r2r_like": true, or the name contains "r2r".
  bool r2r_like = false;
  std::map<std::string, SplitStats> stats;  // by split
  std::vector<OracleResults> oracles;
  // The oracles' STOP radius and look-ahead (m) their results were made with
  // ("oracle_settings"; NaN: not recorded, which means VLN-CE's 0.5 and LAW's 0.5).
  double oracle_stop_radius = NAN, oracle_lookahead = NAN;
};

// One evaluation on a pre-registered experiment's test split (a line of
// OUT/test_looks.jsonl, written before it ran).
struct Look {
  int look = 0;
  std::string run, checkpoint, split, started, why, commit, registered_commit;
  int64_t iteration = 0;
  bool code_as_registered = false;
};

struct Experiment {
  std::string summary_path;
  std::string base_dir;  // directory of summary.json
  std::string name, preset, commit, started;
  double wall_s = NAN;
  std::string host;  // "2 cores, <cpu>", or empty
  std::vector<std::string> commands;
  std::string config_path;  // as resolved; empty when summary.json names none
  std::string config_text;  // its contents; empty when the file is missing
  std::vector<Dataset> datasets;
  std::vector<Run> runs;
  // What the report computed from the datasets' splits and scenes, to read in
  // their place when they are not there ("derived" in summary.json; empty: none).
  std::string derived_path;
  // A pre-registered experiment: its registration ("preregistration") and every
  // look at its test split ("test_looks"); empty otherwise.
  std::optional<Preregistration> preregistration;
  std::vector<Look> looks;
  // "path_mm" when every results file's episodes carry the path their nDTW was
  // computed on (a pack since the pre-registered experiment); empty for older packs,
  // which keep positions for a few agents at 1 cm, or none.
  std::string positions;

  const Dataset* FindDataset(const std::string& name) const;
};

// Everything summary.json names, validated: datasets with unique names, runs of
// known datasets with unique (dataset, supervision, seed), each with at least
// one eval, evals of a run unique per (split, iteration), every results file read.
core::Result<Experiment> LoadExperiment(const std::string& summary_path);

}  // namespace law::tools::experiment
