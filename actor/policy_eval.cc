#include "actor/policy_eval.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <mutex>
#include <thread>

#include "common/core/progress.h"
#include "common/sim/vec_env.h"

namespace law::actor {

using core::Result;
using core::Status;

namespace {

// What the workers share: the episodes still to start, the results, the progress.
struct Shared {
  const eval::SplitWorlds& split;
  const std::vector<size_t>& order;
  const PolicyEvalOptions& opt;
  std::vector<eval::EpisodeResult>& results;
  std::atomic<size_t> next{0};
  std::mutex mu;  // the progress line
  core::Progress progress;
  void Done() {
    if (!opt.progress) return;
    std::lock_guard lock(mu);
    progress.Add();
  }
};

// One batched loop: K slots of a VecEnv driven by `policy`, taking episodes
// from the shared queue until it is empty.
Status RunWorker(Shared& sh, policy::ActingPolicy& policy, int K) {
  const auto& eps = sh.split.split.data.episodes;
  const auto& pc = policy.config();
  sim::SimConfig sc;
  sc.camera.width = sc.camera.height = pc.rgb_size;
  sc.depth_size = pc.depth_size;
  sc.max_steps = sh.opt.max_steps;
  sim::VecEnv env(K, sc, /*threads=*/1);  // this worker's thread steps its simulators
  policy.ResetStates(K);
  struct Slot {
    size_t result = 0;  // index into results
    std::shared_ptr<const sim::World> world;
    std::vector<geometry::Vec3> positions;
    std::vector<int> actions;
    int prev = -1;
    bool active = false;
  };
  std::vector<Slot> slots(K);
  auto fail = [&](size_t r, const Status& st) {
    sh.results[r].episode_id = eps[sh.order[r]].episode_id;
    sh.results[r].status = st;
    sh.results[r].metrics.ne = INFINITY;
    sh.Done();
  };
  // Starts the next runnable episode in slot k (episodes that cannot start are
  // recorded as failed and passed over).
  auto start = [&](int k) -> Status {
    Slot& s = slots[k];
    s.active = false;
    for (size_t r; (r = sh.next.fetch_add(1)) < sh.order.size();) {
      const auto& ep = eps[sh.order[r]];
      if (ep.goals.empty()) {
        fail(r, Status::InvalidArgument("episode {} has no goal", ep.episode_id));
        continue;
      }
      auto w = sh.split.worlds->Get(ep.scene_id);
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
      s.actions.clear();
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
    if (running.empty()) return Status::Ok();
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
      s.actions.push_back(s.prev);
      if (!env.outcome(k).done) continue;
      const auto& ep = eps[sh.order[s.result]];
      auto& r = sh.results[s.result];
      r = eval::ScoreEpisode(*s.world, ep, sh.split.split.Gt(ep.episode_id), std::move(s.positions),
                             env.outcome(k).stopped, sh.opt.metric_params);
      r.actions = std::move(s.actions);
      sh.Done();
      LAW_RETURN_IF_ERROR(start(k));
    }
  }
}

Result<std::vector<eval::EpisodeResult>> Evaluate(const eval::SplitWorlds& split,
                                                  const std::vector<policy::ActingPolicy*>& policies,
                                                  const PolicyEvalOptions& opt) {
  const auto& eps = split.split.data.episodes;
  std::vector<size_t> order = opt.episodes;
  if (order.empty())
    for (size_t i = 0; i < eps.size(); ++i) order.push_back(i);
  for (size_t i : order)
    if (i >= eps.size()) return Status::InvalidArgument("episode index {} of a split of {}", i, eps.size());
  std::vector<eval::EpisodeResult> results(order.size());
  Shared sh{split, order, opt, results, {}, {}, core::Progress("eval", order.size(), "episodes")};
  const int W = static_cast<int>(policies.size());
  const int K = std::max(1, std::min<int>(opt.envs, static_cast<int>((order.size() + W - 1) / std::max(1, W))));
  std::vector<Status> status(W);
  std::vector<std::thread> threads;
  for (int w = 1; w < W; ++w)
    threads.emplace_back([&, w] {
      try {
        status[w] = RunWorker(sh, *policies[w], K);
      } catch (const std::exception& e) {  // the thread's boundary
        status[w] = Status::Internal("evaluation worker {}: {}", w, e.what());
      }
    });
  try {  // this thread's share: what it throws must not leave the workers joinable
    status[0] = RunWorker(sh, *policies[0], K);
  } catch (const std::exception& e) {
    status[0] = Status::Internal("evaluation worker 0: {}", e.what());
  }
  for (auto& t : threads) t.join();
  for (const auto& st : status) LAW_RETURN_IF_ERROR(st);
  if (opt.progress) sh.progress.Finish();
  return results;
}

}  // namespace

Result<std::vector<eval::EpisodeResult>> EvaluatePolicy(const eval::SplitWorlds& split, policy::ActingPolicy& policy,
                                                        const PolicyEvalOptions& options) {
  return Evaluate(split, {&policy}, options);
}

Result<std::vector<eval::EpisodeResult>> EvaluatePolicy(const eval::SplitWorlds& split,
                                                        const PolicyFactory& make_policy,
                                                        const PolicyEvalOptions& options) {
  std::vector<std::unique_ptr<policy::ActingPolicy>> owned;
  std::vector<policy::ActingPolicy*> policies;
  for (int w = 0; w < std::max(1, options.workers); ++w) {
    LAW_ASSIGN_OR_RETURN(auto p, make_policy());
    policies.push_back(p.get());
    owned.push_back(std::move(p));
  }
  return Evaluate(split, policies, options);
}

}  // namespace law::actor
