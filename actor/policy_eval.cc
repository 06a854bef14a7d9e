#include "actor/policy_eval.h"

#include <algorithm>
#include <cmath>

#include "common/core/progress.h"
#include "common/sim/vec_env.h"

namespace law::actor {

using core::Result;
using core::Status;

Result<std::vector<eval::EpisodeResult>> EvaluatePolicy(const eval::SplitWorlds& split, policy::ActingPolicy& policy,
                                                        const PolicyEvalOptions& opt) {
  const auto& eps = split.split.data.episodes;
  std::vector<size_t> order = opt.episodes;
  if (order.empty())
    for (size_t i = 0; i < eps.size(); ++i) order.push_back(i);
  for (size_t i : order)
    if (i >= eps.size()) return Status::InvalidArgument("episode index {} of a split of {}", i, eps.size());
  std::vector<eval::EpisodeResult> results(order.size());
  const auto& pc = policy.config();
  sim::SimConfig sc;
  sc.camera.width = sc.camera.height = pc.rgb_size;
  sc.depth_size = pc.depth_size;
  sc.max_steps = opt.max_steps;
  const int K = std::max(1, std::min<int>(opt.envs, static_cast<int>(order.size())));
  sim::VecEnv env(K, sc, opt.threads);
  policy.ResetStates(K);
  core::Progress progress("eval", order.size(), "episodes");

  struct Slot {
    size_t result = 0;  // index into results
    std::shared_ptr<const sim::World> world;
    std::vector<geometry::Vec3> positions;
    int prev = -1;
    bool active = false;
  };
  std::vector<Slot> slots(K);
  size_t next = 0;
  auto fail = [&](size_t r, const Status& st) {
    results[r].episode_id = eps[order[r]].episode_id;
    results[r].status = st;
    results[r].metrics.ne = INFINITY;
    if (opt.progress) progress.Add();
  };
  // Starts the next runnable episode in slot k (episodes that cannot start are
  // recorded as failed and passed over).
  auto start = [&](int k) -> Status {
    Slot& s = slots[k];
    s.active = false;
    while (next < order.size()) {
      const size_t r = next++;
      const auto& ep = eps[order[r]];
      if (ep.goals.empty()) {
        fail(r, Status::InvalidArgument("episode {} has no goal", ep.episode_id));
        continue;
      }
      auto w = split.worlds->Get(ep.scene_id);
      if (!w.ok()) {
        fail(r, w.status().WithContext("episode " + ep.episode_id));
        continue;
      }
      if (auto st = env.Reset(k, *w, {ep.start_position, ep.StartQuat()}); !st.ok()) {
        fail(r, st.WithContext("episode " + ep.episode_id));
        continue;
      }
      LAW_RETURN_IF_ERROR(policy.StartEpisode(k, ep.instruction_tokens));
      s.result = r;
      s.world = *w;
      s.positions = {env.sim(k).pose().position};
      s.prev = -1;
      s.active = true;
      return Status::Ok();
    }
    return Status::Ok();
  };
  for (int k = 0; k < K; ++k) LAW_RETURN_IF_ERROR(start(k));
  std::vector<sim::Action> actions(K, sim::Action::kStop);
  std::vector<bool> active(K, false);
  for (;;) {
    std::vector<int> running;
    std::vector<const float*> depth;
    std::vector<const uint8_t*> rgb;
    std::vector<int> prev;
    for (int k = 0; k < K; ++k)
      if (slots[k].active) {
        running.push_back(k);
        depth.push_back(env.depth(k));
        rgb.push_back(env.rgb(k));
        prev.push_back(slots[k].prev);
      }
    if (running.empty()) break;
    LAW_ASSIGN_OR_RETURN(auto acts, policy.Act(running, depth, rgb, prev, /*sample=*/false, nullptr));
    std::fill(active.begin(), active.end(), false);
    for (size_t i = 0; i < running.size(); ++i) {
      actions[running[i]] = static_cast<sim::Action>(acts[i]);
      active[running[i]] = true;
      slots[running[i]].prev = acts[i];
    }
    LAW_RETURN_IF_ERROR(env.Step(actions, active));
    for (int k : running) {
      Slot& s = slots[k];
      s.positions.push_back(env.sim(k).pose().position);
      if (!env.outcome(k).done) continue;
      const auto& ep = eps[order[s.result]];
      results[s.result] = eval::ScoreEpisode(*s.world, ep, split.split.Gt(ep.episode_id), std::move(s.positions),
                                             env.outcome(k).stopped, opt.metric_params);
      if (opt.progress) progress.Add();
      LAW_RETURN_IF_ERROR(start(k));
    }
  }
  if (opt.progress) progress.Finish();
  return results;
}

}  // namespace law::actor
