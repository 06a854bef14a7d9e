// Greedy evaluation of a policy over a split, batched: K episodes run at once
// in one VecEnv (the engine the collector steps), and every step is one
// batched forward pass of the policy for all running episodes, in place of one
// simulator and one policy per episode. A slot whose episode ends (STOP or
// max_steps) starts the split's next episode at once, so the batch stays full.
// Used by `law eval`, the evaluation actor and the experiment.
#pragma once

#include <cstddef>
#include <vector>

#include "common/eval/evaluator.h"
#include "common/policy/policy.h"

namespace law::actor {

struct PolicyEvalOptions {
  int envs = 8;     // episodes at once (K)
  int threads = 0;  // simulator threads (0 = all cores)
  int max_steps = 500;
  metrics::MetricParams metric_params;
  bool progress = true;
  std::vector<size_t> episodes;  // indices into the split's episodes, in this order (empty: all)
};

// One result per episode, in the order of `options.episodes` (or the split's).
// An episode that cannot be run (an unreachable start, say) is a result with
// its status set; a policy error ends the evaluation with that error.
core::Result<std::vector<eval::EpisodeResult>> EvaluatePolicy(const eval::SplitWorlds& split,
                                                              policy::ActingPolicy& policy,
                                                              const PolicyEvalOptions& options);

}  // namespace law::actor
