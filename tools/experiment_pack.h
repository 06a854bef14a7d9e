// The compact copy of an experiment the repository keeps (`law experiment-pack
// OUT PACK [--merge]`): per-episode results gzipped without actions, each
// episode's positions as the path its nDTW was computed on ("path_mm": the
// positions with every repeat of the one before left out, as the metric leaves
// them out, at 1 mm, the first point then each point's difference from the one
// before, x y z in turn), metrics rounded to 5 decimals, train logs, the
// learner's collect-phase throughput, the datasets' statistics, a pre-registered
// experiment's registration and test-split looks, and a summary.json naming them
// (experiment_summary.h). `law experiment-report --summary PACK/summary.json
// --write-derived PACK/derived.json` writes the report from it; what that
// computes from the datasets (which stay outside) goes to derived.json.
//
// merge keeps what PACK already holds of the same experiment (the same preset
// and config) that OUT does not: its runs and datasets, its derived file, its
// calls (commits, wall time, commands). So the parts of one experiment can be run
// in separate calls, even on separate machines, into one pack: OUT's runs replace
// the pack's runs of the same name. Without merge the pack is written anew,
// unless that would drop runs it holds of the same preset and config (refused:
// merge, or remove the pack). Merging another preset or config is refused.
//
// The pack is written beside PACK (PACK.new) and swapped in: an error on the
// way (named, with the file) leaves PACK as it was and PACK.new removed.
#pragma once

#include <string>

#include "common/core/status.h"

namespace law::tools::experiment {

core::Status PackExperiment(const std::string& out, const std::string& pack, bool merge);

// One results file (law eval --out) as the pack keeps it, as JSON text:
// actions dropped, floats among the metrics rounded to 5 decimals, positions
// replaced by path_mm (above).
core::Result<std::string> PackResults(const std::string& results_json, const std::string& origin);

}  // namespace law::tools::experiment
