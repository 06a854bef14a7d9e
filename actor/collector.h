// Collects DAgger trajectories: K simulators stepped together, every state
// labelled by the oracle, the action taken from the expert with probability beta
// (per step) and otherwise sampled from the policy, one batched policy forward
// pass for all K environments per step. Finished episodes go to a sink as
// records (idl/law_records.proto).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "common/core/rng.h"
#include "common/eval/evaluator.h"
#include "common/oracle/oracle.h"
#include "common/policy/policy.h"
#include "common/store/trajectory.h"

namespace law::actor {

// Which expert labels the states: one oracle, or the paper's mixtures of two:
// "A+B" (both labels kept, the loss averages them) and "A|B" (each episode
// labelled by one of them, chosen at random).
struct Supervision {
  enum class Mix { kSingle, kBoth, kEither };
  oracle::OracleSpec first;
  std::optional<oracle::OracleSpec> second;
  Mix mix = Mix::kSingle;
  std::string Name() const;
};
// "law-pano", "goal+law-pano", "goal|law-pano".
core::Result<Supervision> ParseSupervision(const std::string& text);

struct CollectorOptions {
  int envs = 4;
  int threads = 0;     // simulator/oracle worker threads (0 = all cores)
  int max_steps = 500;
  int depth_size = 64;
  int rgb_size = 64;
  float hfov_deg = 90;
  uint32_t actor_id = 0;
  uint64_t run_id = 0;
};

class Collector {
 public:
  // `worlds` must already hold every scene of `split` (see WorldCache); `policy`
  // is used from the calling thread only and may be null when beta is always 1.
  Collector(const episodes::Dataset& split, const episodes::GroundTruthMap* gt, eval::WorldCache& worlds,
            policy::ActingPolicy* policy, const CollectorOptions& options);

  // Collects `count` episodes drawn (without replacement, reshuffled when used up)
  // with `rng`; records get seq numbers from `first_seq`.
  core::Status Collect(int count, double beta, const Supervision& supervision, int iteration, uint64_t policy_version,
                       uint64_t first_seq, core::Rng& rng,
                       const std::function<core::Status(store::TrajectoryRecord&&)>& sink);

 private:
  const episodes::Dataset& split_;
  const episodes::GroundTruthMap* gt_;
  eval::WorldCache& worlds_;
  policy::ActingPolicy* policy_;
  CollectorOptions opt_;
  std::vector<size_t> order_;
  size_t next_ = 0;
};

}  // namespace law::actor
