#include "common/eval/evaluator.h"

#include <cmath>
#include <filesystem>
#include <mutex>

#include "common/core/progress.h"
#include "common/core/thread_pool.h"

namespace law::eval {

using core::Result;
using core::Status;

Result<SplitWorlds> OpenSplit(const std::string& dataset_dir, const std::string& split, const std::string& scenes_dir,
                              bool require_gt) {
  SplitWorlds out;
  LAW_ASSIGN_OR_RETURN(out.split, episodes::LoadSplit(dataset_dir, split, require_gt));
  out.worlds = std::make_unique<sim::WorldCache>(scenes_dir.empty() ? dataset_dir + "/scenes" : scenes_dir);
  for (const auto& e : out.split.data.episodes) {
    auto w = out.worlds->Get(e.scene_id);
    if (!w.ok()) return w.status().WithContext("episode " + e.episode_id);
  }
  return out;
}

EpisodeResult RunEpisode(std::shared_ptr<const sim::World> world, const episodes::Episode& ep,
                         const episodes::GroundTruth* gt, const AgentFn& agent, const EvalOptions& opt) {
  EpisodeResult r;
  r.episode_id = ep.episode_id;
  sim::SimConfig cfg;
  cfg.render_rgb = cfg.render_depth = false;
  cfg.max_steps = opt.max_steps;
  sim::Simulator sim(world, cfg);
  auto fail = [&](const Status& s) {
    r.status = s;
    r.metrics.ne = INFINITY;
    return r;
  };
  if (ep.goals.empty()) return fail(Status::InvalidArgument("episode {} has no goal", ep.episode_id));
  if (auto st = sim.Reset({ep.start_position, ep.StartQuat()}); !st.ok()) return fail(st);
  r.positions.push_back(sim.pose().position);
  while (!sim.last().done) {
    auto a = agent(sim);
    if (!a.ok()) return fail(a.status());
    auto o = sim.Step(*a);
    if (!o.ok()) return fail(o.status());
    r.positions.push_back(sim.pose().position);
    r.actions.push_back(static_cast<int>(*a));
  }
  auto actions = std::move(r.actions);
  r = ScoreEpisode(*world, ep, gt, std::move(r.positions), sim.last().stopped, opt.metric_params);
  r.actions = std::move(actions);
  return r;
}

EpisodeResult ScoreEpisode(const sim::World& world, const episodes::Episode& ep, const episodes::GroundTruth* gt,
                           std::vector<geometry::Vec3> positions, bool stopped, const metrics::MetricParams& params) {
  EpisodeResult r;
  r.episode_id = ep.episode_id;
  r.positions = std::move(positions);
  r.stopped = stopped;
  const auto& nav = world.navmesh();
  metrics::EpisodeInput in;
  in.positions = r.positions;
  in.stopped = r.stopped;
  in.goal = ep.goal();
  in.start_goal_geodesic =
      ep.geodesic_distance > 0 ? ep.geodesic_distance : nav.GeodesicDistance(ep.start_position, in.goal);
  if (gt) in.reference_dense = gt->locations;
  in.waypoints = ep.reference_path;
  r.metrics = metrics::Evaluate(
      in, [&](const geometry::Vec3& a, const geometry::Vec3& b) { return nav.GeodesicDistance(a, b); }, params);
  return r;
}

Result<std::vector<EpisodeResult>> RunSplit(const SplitWorlds& s, const AgentFactory& factory, const EvalOptions& opt) {
  const auto& d = s.split.data;
  const int n = static_cast<int>(d.episodes.size());
  std::vector<std::shared_ptr<const sim::World>> ep_world(n);
  for (int i = 0; i < n; ++i) {
    auto w = s.worlds->Get(d.episodes[i].scene_id);
    if (!w.ok()) return w.status().WithContext("episode " + d.episodes[i].episode_id);
    ep_world[i] = *w;
  }
  std::vector<EpisodeResult> results(n);
  core::ThreadPool pool(opt.threads);
  core::Progress progress("eval", static_cast<uint64_t>(n), "episodes");
  std::mutex mu;
  pool.ParallelFor(n, [&](int i) {
    const auto& ep = d.episodes[i];
    const episodes::GroundTruth* g = s.split.Gt(ep.episode_id);
    auto agent = factory(*ep_world[i], ep, g);
    if (!agent.ok()) {
      results[i].episode_id = ep.episode_id;
      results[i].status = agent.status();
      results[i].metrics.ne = INFINITY;
    } else {
      results[i] = RunEpisode(ep_world[i], ep, g, *agent, opt);
    }
    if (opt.progress) {
      std::lock_guard<std::mutex> lock(mu);
      progress.Add();
    }
  });
  if (opt.progress) progress.Finish();
  return results;
}

AgentFactory OracleAgentFactory(const oracle::OracleSpec& spec) {
  return [spec](const sim::World& w, const episodes::Episode& ep, const episodes::GroundTruth* gt) -> Result<AgentFn> {
    LAW_ASSIGN_OR_RETURN(auto o, oracle::MakeOracle(spec, w.navmesh(), ep, gt));
    std::shared_ptr<oracle::Oracle> shared(std::move(o));
    return AgentFn([shared](const sim::Simulator& s) { return shared->Label(s.pose()); });
  };
}

EvalSummary Summarize(const std::vector<EpisodeResult>& results) {
  std::vector<metrics::EpisodeMetrics> ms;
  EvalSummary s;
  for (const auto& r : results) {
    if (!r.status.ok())
      ++s.errors;
    else
      ms.push_back(r.metrics);
  }
  s.means = metrics::Aggregate(ms);
  return s;
}

std::map<std::string, double> EvalSummary::ToMap() const {
  auto m = means.ToMap();
  m["errors"] = errors;
  return m;
}

NoStopEnds CountNoStopEnds(const std::vector<EpisodeResult>& results, int stuck_steps) {
  NoStopEnds e;
  for (const auto& r : results) {
    if (!r.status.ok() || r.actions.size() + 1 != r.positions.size()) continue;
    ++e.episodes;
    if (r.stopped) continue;
    ++e.no_stop;
    size_t still = r.actions.size();  // the first step of the run of steps that did not move the agent
    while (still > 0 && (r.positions[still] - r.positions[still - 1]).norm() <= 0.01f) --still;
    if (r.actions.size() - still < static_cast<size_t>(std::max(1, stuck_steps))) {
      ++e.moving;
      continue;
    }
    bool turns = false, forward = false;
    for (size_t t = still; t < r.actions.size(); ++t) (r.actions[t] == 1 ? forward : turns) = true;
    ++(turns && forward ? e.both : turns ? e.turning : e.pressing_forward);
  }
  return e;
}

std::string NoStopLine(const NoStopEnds& e, int stuck_steps) {
  return fmt::format(
      "no STOP: {} of {} episodes; stuck {}+ steps turning in place {}, pressing forward {}, both {}; moving {}",
      e.no_stop, e.episodes, stuck_steps, e.turning, e.pressing_forward, e.both, e.moving);
}

std::map<std::string, double> NoStopSummary(const NoStopEnds& e) {
  if (e.episodes == 0) return {};
  const double n = e.episodes;
  return {{"no_stop", e.no_stop / n},
          {"no_stop_turning", e.turning / n},
          {"no_stop_pressing_forward", e.pressing_forward / n}};
}

std::string MetricsTable(const metrics::MetricMeans& m) {
  return fmt::format(
      "{:>7} {:>7} {:>6} {:>6} {:>6} {:>6} {:>6} {:>6}\n{:7.2f} {:7.2f} {:6.3f} {:6.3f} {:6.3f} {:6.3f} {:6.3f} "
      "{:6.3f}\n",
      "TL", "NE", "OS", "SR", "SPL", "nDTW", "SDTW", "WA", m.tl, m.ne, m.os, m.success, m.spl, m.ndtw, m.sdtw, m.wa);
}

}  // namespace law::eval
