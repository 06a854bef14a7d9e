// Greedy evaluation of a policy over a split, batched: K episodes run at once
// in one VecEnv (the engine the collector steps), and every step is one
// batched forward pass of the policy for all running episodes, in place of one
// simulator and one policy per episode. A slot whose episode ends (STOP or
// max_steps) starts the next episode at once, so the batch stays full. With W
// workers, W such loops (each its own policy and VecEnv, on its own thread)
// take the episodes from one queue. Results do not depend on K or W (greedy
// actions, and every episode's slot is its own). Used by `law eval`, the
// evaluation actor and the experiment.
#pragma once

#include <cstddef>
#include <functional>
#include <memory>
#include <vector>

#include "common/eval/evaluator.h"
#include "common/policy/policy.h"

namespace law::actor {

struct PolicyEvalOptions {
  int envs = 16;    // episodes at once per worker (K)
  int workers = 1;  // batched loops in parallel (W), one thread and one policy each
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
// With options.workers policies made by `make_policy` (each loaded with the
// same weights).
using PolicyFactory = std::function<core::Result<std::unique_ptr<policy::ActingPolicy>>()>;
core::Result<std::vector<eval::EpisodeResult>> EvaluatePolicy(const eval::SplitWorlds& split,
                                                              const PolicyFactory& make_policy,
                                                              const PolicyEvalOptions& options);

}  // namespace law::actor
