// Collects DAgger trajectories as a stepper that the actor's loop drives: each
// Step() advances all K environments of one VecEnv once (render, label every
// state with the oracle, one batched policy forward, beta-mix per step) and
// hands back the episodes that finished. A slot whose episode finished draws its
// next one at once (below beta 1 serially after the pass, in slot order; at beta
// 1 within the pass, where which slot gets which draw depends on the threads but
// no record does) and starts it (oracles, reset, first view) in its next step on
// the pool, beside the other slots' steps. Between two steps the owner may load
// new weights into the policy and call SetPolicyVersion: episodes running then
// go on with the new weights.
//
// Episodes are draws from one endless sequence per actor: passes over the split,
// each in an order derived from (seed, actor id, pass), so consecutive
// iterations continue where the last one stopped (as VLN-CE's episode iterator
// does) and every episode is used before any repeats. Draw j of a plan is the
// actor's global draw first_draw + j, and that global index is the record's seq:
// (actor, run, seq) names one draw for good, so a resumed iteration (or a
// restarted actor) skips exactly the draws already stored.
#pragma once

#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/config/train_config.h"
#include "common/core/rng.h"
#include "common/eval/evaluator.h"
#include "common/oracle/oracle.h"
#include "common/policy/policy.h"
#include "common/sim/vec_env.h"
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
  int threads = 0;  // simulator/oracle worker threads (0 = all cores)
  int max_steps = agent::kMaxSteps;
  uint64_t seed = 0;
  uint32_t actor_id = 0;
  uint64_t run_id = 0;
  float success_distance = metrics::MetricParams{}.success_distance;
  float stop_radius = agent::kGoalRadius;    // the oracles' (OracleSpec::stop_radius; dagger.stop_radius)
  float law_lookahead = agent::kGoalRadius;  // LAW's candidates (OracleSpec::lookahead; dagger.law_lookahead)
  bool sample_actions = true;                // the policy's actions: sampled (VLN-CE) or greedy (dagger.sample_actions)
  // When no slot's episode lets the policy act (beta 1), each slot takes up to
  // this many steps in one pass over the pool (its episode's end stops it), so
  // the threads meet at a barrier once per this many steps instead of every step.
  // The records do not depend on it (nor on the threads). 16 steps of 4 envs
  // on 2 threads take ~6 ms at the CPU default's sizes: pause, stop and new
  // weights are still seen within milliseconds.
  int steps_per_pass = 16;
};

// The collector's options a training config sets (collect.*, dagger.stop_radius,
// law_lookahead, sample_actions, seed): one mapping for law-actor and `law train`;
// the caller adds who it is (actor_id, run_id).
CollectorOptions CollectorOptionsFrom(const config::TrainConfig& config);

// What one iteration of collection does.
struct IterationPlan {
  int iteration = 0;
  double beta = 1;
  Supervision supervision;
  uint64_t policy_version = 0;
  uint64_t first_draw = 0;  // global index (= seq) of this plan's draw 0
  int64_t episodes = -1;    // draws 0 .. episodes-1; -1 = no end (the service's actors)
  std::set<uint64_t> skip;  // global draw indices already stored (not collected again)
};

// Seconds spent per phase since the collector was made (for status reports).
struct CollectorTimes {
  double render_step = 0;  // simulators stepping and rendering
  double label = 0;        // oracle labels
  double inference = 0;    // the policy's batched forward
  double record = 0;       // copying observations into records
};

class Collector {
 public:
  // `split` must outlive the collector. `policy` (at the sensor sizes of its
  // config) acts when beta < 1 and may be null when beta is always 1; the
  // collector calls it from the driving thread only.
  Collector(const eval::SplitWorlds& split, policy::ActingPolicy* policy, int depth_size, int rgb_size,
            const CollectorOptions& options);
  ~Collector();

  // Starts an iteration: slots that are still running an episode of the previous
  // plan finish it under that plan (sync callers step until idle() first).
  core::Status Begin(IterationPlan plan);
  // Advances every running environment one step (at beta 1, up to
  // options.steps_per_pass steps, and a slot whose episode ends starts its next
  // draw within them); finished episodes are appended to `finished`, and the
  // environment steps taken (each labelled and recorded) to `steps_taken`.
  core::Status Step(std::vector<store::TrajectoryRecord>* finished, int* steps_taken = nullptr);
  // No episode running and none left to start in this plan.
  bool idle() const;
  // Stop starting new episodes (running ones finish).
  void Drain() { draining_ = true; }
  void SetPolicyVersion(uint64_t version) { policy_version_ = version; }
  const CollectorTimes& times() const { return times_; }
  int running() const;
  // The global draw index the next episode will get (where a following plan continues).
  uint64_t next_draw() const { return plan_.first_draw + next_draw_; }

 private:
  struct Slot;
  core::Status StartNext(int k);
  void Finish(int k, std::vector<store::TrajectoryRecord>* finished);  // slot k's episode ended: its record out
  core::Status MakeOracles(int k);
  core::Status ResetSlot(int k);
  const episodes::Episode& DrawEpisode(uint64_t draw);

  const eval::SplitWorlds& split_;
  policy::ActingPolicy* policy_;
  CollectorOptions opt_;
  sim::VecEnv env_;
  std::vector<std::unique_ptr<Slot>> slots_;
  IterationPlan plan_;
  bool begun_ = false, draining_ = false;
  uint64_t next_draw_ = 0;
  uint64_t policy_version_ = 0;
  std::vector<size_t> order_;  // the episode order of the current pass
  uint64_t order_pass_ = UINT64_MAX;
  core::Rng sample_rng_{0};  // policy sampling
  CollectorTimes times_;
};

}  // namespace law::actor
