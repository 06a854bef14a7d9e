// Runs an agent over the episodes of a split and scores it with every VLN
// metric. The agent is any function from the simulator state to an action: an
// oracle here, a trained policy later (same loop, same results format).
#pragma once

#include <functional>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "common/episodes/episode.h"
#include "common/metrics/metrics.h"
#include "common/oracle/oracle.h"
#include "common/sim/simulator.h"
#include "common/sim/world_cache.h"

namespace law::eval {

struct EpisodeResult {
  std::string episode_id;
  std::vector<geometry::Vec3> positions;  // start, then one per step
  std::vector<int> actions;               // one per step (sim::Action: 0 STOP, 1 FORWARD, 2 LEFT, 3 RIGHT)
  bool stopped = false;
  metrics::EpisodeMetrics metrics;
  core::Status status;  // not OK if the episode could not be run (e.g. unreachable goal)
};

// A split ready to run: episodes, ground truth, and the World of every scene it
// uses, loaded (a scene that fails to load is an error naming the episode).
struct SplitWorlds {
  episodes::Split split;
  std::unique_ptr<sim::WorldCache> worlds;
};
// `scenes_dir` empty = DATASET_DIR/scenes.
core::Result<SplitWorlds> OpenSplit(const std::string& dataset_dir, const std::string& split,
                                    const std::string& scenes_dir = "", bool require_gt = false);

// Chooses the next action for the simulator's state (called once per step).
using AgentFn = std::function<core::Result<sim::Action>(const sim::Simulator&)>;
// Makes the agent for one episode (e.g. an oracle built for its waypoints).
using AgentFactory =
    std::function<core::Result<AgentFn>(const sim::World&, const episodes::Episode&, const episodes::GroundTruth*)>;

// Agents that follow an oracle (goal, law-pano, ...), built per episode.
AgentFactory OracleAgentFactory(const oracle::OracleSpec& spec);

struct EvalOptions {
  int threads = 0;  // 0 = all cores
  int max_steps = 500;
  metrics::MetricParams metric_params;
  bool progress = true;
};

// One episode: reset at the start pose, step the agent until STOP or the limit,
// then score. Errors are recorded in the result, not thrown.
EpisodeResult RunEpisode(std::shared_ptr<const sim::World> world, const episodes::Episode& ep,
                         const episodes::GroundTruth* gt, const AgentFn& agent, const EvalOptions& options);

// Scores an episode the agent walked: `positions` (the start, then one per
// step) and whether it called STOP, with every metric against the episode's
// goal, reference path and (when given) dense ground truth.
EpisodeResult ScoreEpisode(const sim::World& world, const episodes::Episode& ep, const episodes::GroundTruth* gt,
                           std::vector<geometry::Vec3> positions, bool stopped,
                           const metrics::MetricParams& params = {});

// Every episode of the split, in parallel.
core::Result<std::vector<EpisodeResult>> RunSplit(const SplitWorlds& split, const AgentFactory& factory,
                                                  const EvalOptions& options);

// A split's metrics: the means over the episodes that ran, and how many failed.
struct EvalSummary {
  metrics::MetricMeans means;
  int errors = 0;
  // results.json's summary: the means' keys and "errors".
  std::map<std::string, double> ToMap() const;
};
EvalSummary Summarize(const std::vector<EpisodeResult>& results);

// The episodes that ran out of steps (no STOP), by what the agent did after it
// last moved: stuck when no step of its last `stuck_steps` moved it (1 cm), and
// then only turning in place, only pressing forward into something, or both;
// else still moving. Episodes with an error or without actions are left out.
struct NoStopEnds {
  int episodes = 0, no_stop = 0, turning = 0, pressing_forward = 0, both = 0, moving = 0;
};
NoStopEnds CountNoStopEnds(const std::vector<EpisodeResult>& results, int stuck_steps = 50);
// "no STOP: 40 of 400 episodes; stuck 50+ steps turning in place 27, pressing forward 13, both 0; moving 0".
std::string NoStopLine(const NoStopEnds& e, int stuck_steps = 50);
// The same as summary entries: no_stop, no_stop_turning, no_stop_pressing_forward (shares of the episodes).
std::map<std::string, double> NoStopSummary(const NoStopEnds& e);
// "TL NE OS SR SPL nDTW SDTW WA" header and one row of values.
std::string MetricsTable(const metrics::MetricMeans& means);

// results.json: {"summary": {metric: value}, "episodes": [{"episode_id", "positions",
// "actions", "stopped", "metrics": {"tl", "ne", "os", "success", "spl", "ndtw", "sdtw", "wa"}}]}
core::Status WriteResults(const std::string& path, const std::vector<EpisodeResult>& results,
                          const std::map<std::string, double>& extra_summary = {});

}  // namespace law::eval
