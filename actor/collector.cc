#include "actor/collector.h"

#include <algorithm>
#include <cmath>

#include "common/core/progress.h"
#include "common/core/thread_pool.h"

namespace law::actor {

using core::Result;
using core::Status;

std::string Supervision::Name() const {
  if (mix == Mix::kSingle) return first.Name();
  return first.Name() + (mix == Mix::kBoth ? "+" : "|") + second->Name();
}

Result<Supervision> ParseSupervision(const std::string& text) {
  Supervision s;
  for (char sep : {'+', '|'}) {
    auto pos = text.find(sep);
    if (pos == std::string::npos) continue;
    LAW_ASSIGN_OR_RETURN(s.first, oracle::ParseOracle(text.substr(0, pos)));
    LAW_ASSIGN_OR_RETURN(auto second, oracle::ParseOracle(text.substr(pos + 1)));
    s.second = second;
    s.mix = sep == '+' ? Supervision::Mix::kBoth : Supervision::Mix::kEither;
    return s;
  }
  LAW_ASSIGN_OR_RETURN(s.first, oracle::ParseOracle(text));
  return s;
}

Collector::Collector(const episodes::Dataset& split, const episodes::GroundTruthMap* gt, eval::WorldCache& worlds,
                     policy::ActingPolicy* policy, const CollectorOptions& options)
    : split_(split), gt_(gt), worlds_(worlds), policy_(policy), opt_(options) {}

namespace {

// One environment slot and the episode running in it.
struct Slot {
  std::shared_ptr<const sim::World> world;
  std::unique_ptr<sim::Simulator> sim;
  const episodes::Episode* ep = nullptr;
  std::unique_ptr<oracle::Oracle> oracle, oracle2;
  store::TrajectoryRecord record;
  std::vector<float> depth;
  std::vector<uint8_t> rgb;
  int prev_action = -1;
  int label = 0, label2 = -1;
  float start_geodesic = 1;
  Status status;
  bool active = false;
};

}  // namespace

Status Collector::Collect(int count, double beta, const Supervision& sup, int iteration, uint64_t policy_version,
                          uint64_t first_seq, core::Rng& rng, const std::function<Status(store::TrajectoryRecord&&)>& sink) {
  if (split_.episodes.empty()) return Status::InvalidArgument("no episodes to collect from");
  if (beta < 1.0 && !policy_) return Status::InvalidArgument("beta {} < 1 needs a policy", beta);
  const int K = std::max(1, std::min(opt_.envs, count));
  std::vector<Slot> slots(K);
  if (policy_) policy_->ResetStates(K);
  core::ThreadPool pool(opt_.threads);
  core::Progress progress("collect", static_cast<uint64_t>(count), "episodes");
  int started = 0, finished = 0;

  auto next_episode = [&]() -> const episodes::Episode* {
    if (next_ >= order_.size()) {
      order_.resize(split_.episodes.size());
      for (size_t i = 0; i < order_.size(); ++i) order_[i] = i;
      for (size_t i = order_.size(); i > 1; --i) std::swap(order_[i - 1], order_[rng.UniformInt(0, static_cast<int64_t>(i) - 1)]);
      next_ = 0;
    }
    return &split_.episodes[order_[next_++]];
  };
  auto start = [&](int k) -> Status {
    Slot& s = slots[k];
    s.ep = next_episode();
    LAW_ASSIGN_OR_RETURN(s.world, worlds_.Get(s.ep->scene_id));
    const episodes::GroundTruth* gt = nullptr;
    if (gt_) {
      auto it = gt_->find(s.ep->episode_id);
      if (it != gt_->end()) gt = &it->second;
    }
    oracle::OracleSpec spec = sup.first;
    if (sup.mix == Supervision::Mix::kEither && rng.Bernoulli(0.5)) spec = *sup.second;
    LAW_ASSIGN_OR_RETURN(s.oracle, oracle::MakeOracle(spec, s.world->navmesh(), *s.ep, gt));
    s.oracle2.reset();
    if (sup.mix == Supervision::Mix::kBoth) {
      LAW_ASSIGN_OR_RETURN(s.oracle2, oracle::MakeOracle(*sup.second, s.world->navmesh(), *s.ep, gt));
    }
    sim::SimConfig cfg;
    cfg.render_rgb = cfg.render_depth = false;
    cfg.max_steps = opt_.max_steps;
    s.sim = std::make_unique<sim::Simulator>(s.world, cfg);
    LAW_RETURN_IF_ERROR(s.sim->Reset({s.ep->start_position, s.ep->StartQuat()}));
    s.start_geodesic = std::max(1e-3f, s.world->navmesh().GeodesicDistance(s.sim->pose().position, s.ep->goal()));
    s.record = store::TrajectoryRecord{};
    s.record.episode_id = s.ep->episode_id;
    s.record.scene_id = s.ep->scene_id;
    s.record.instruction_tokens = s.ep->instruction_tokens;
    s.record.depth_size = opt_.depth_size;
    s.record.rgb_size = opt_.rgb_size;
    s.record.policy_version = policy_version;
    s.record.beta = static_cast<float>(beta);
    s.record.actor_id = opt_.actor_id;
    s.record.run_id = opt_.run_id;
    s.record.seq = first_seq + static_cast<uint64_t>(started);
    s.record.oracle = spec.Name() + (s.oracle2 ? "+" + sup.second->Name() : "");
    s.record.dagger_iteration = iteration;
    s.depth.resize(static_cast<size_t>(opt_.depth_size) * opt_.depth_size);
    s.rgb.resize(static_cast<size_t>(opt_.rgb_size) * opt_.rgb_size * 3);
    s.prev_action = -1;
    s.active = true;
    if (policy_) LAW_RETURN_IF_ERROR(policy_->StartEpisode(k, s.ep->instruction_tokens));
    ++started;
    return Status::Ok();
  };
  for (int k = 0; k < K; ++k) LAW_RETURN_IF_ERROR(start(k));

  while (finished < count) {
    // Observe and label every active slot in parallel.
    pool.ParallelFor(K, [&](int k) {
      Slot& s = slots[k];
      if (!s.active) return;
      const auto& pose = s.sim->pose();
      s.status = render::RenderRgbd(s.world->renderer(), pose, opt_.depth_size, opt_.rgb_size, opt_.hfov_deg,
                                    s.depth.data(), s.rgb.data());
      if (!s.status.ok()) return;
      auto a = s.oracle->Label(pose);
      if (!a.ok()) {
        s.status = a.status();
        return;
      }
      s.label = static_cast<int>(*a);
      s.label2 = -1;
      if (s.oracle2) {
        auto b = s.oracle2->Label(pose);
        if (!b.ok()) {
          s.status = b.status();
          return;
        }
        s.label2 = static_cast<int>(*b);
      }
    });
    std::vector<int> envs;
    for (int k = 0; k < K; ++k)
      if (slots[k].active) {
        if (!slots[k].status.ok()) return slots[k].status.WithContext("episode " + slots[k].ep->episode_id);
        envs.push_back(k);
      }
    // One batched forward pass for the policy's actions.
    std::vector<int> policy_action(K, -1);
    if (policy_ && beta < 1.0) {
      std::vector<const float*> d;
      std::vector<const uint8_t*> c;
      std::vector<int> prev;
      for (int k : envs) {
        d.push_back(slots[k].depth.data());
        c.push_back(slots[k].rgb.data());
        prev.push_back(slots[k].prev_action);
      }
      LAW_ASSIGN_OR_RETURN(auto acts, policy_->Act(envs, d, c, prev, /*sample=*/true, &rng));
      for (size_t i = 0; i < envs.size(); ++i) policy_action[envs[i]] = acts[i];
    }
    // Mix, record, step.
    std::vector<int> taken(K, 0);
    for (int k : envs) {
      Slot& s = slots[k];
      taken[k] = (policy_action[k] < 0 || rng.Uniform() < beta) ? s.label : policy_action[k];
      store::StepRecord step;
      step.depth.resize(s.depth.size());
      for (size_t i = 0; i < s.depth.size(); ++i) step.depth[i] = store::QuantizeDepth(s.depth[i]);
      step.rgb = s.rgb;
      step.prev_action = s.prev_action;
      step.oracle_action = s.label;
      step.oracle_action_2 = s.label2;
      step.taken_action = taken[k];
      step.pose = s.sim->pose();
      float g = s.world->navmesh().GeodesicDistance(step.pose.position, s.ep->goal());
      step.progress = std::isfinite(g) ? std::clamp(1.0f - g / s.start_geodesic, 0.0f, 1.0f) : 0.0f;
      s.record.steps.push_back(std::move(step));
    }
    pool.ParallelFor(K, [&](int k) {
      Slot& s = slots[k];
      if (!s.active) return;
      auto o = s.sim->Step(static_cast<sim::Action>(taken[k]));
      s.status = o.ok() ? Status::Ok() : o.status();
    });
    for (int k : envs) {
      Slot& s = slots[k];
      if (!s.status.ok()) return s.status.WithContext("episode " + s.ep->episode_id);
      s.prev_action = taken[k];
      if (!s.sim->last().done) continue;
      s.record.stopped = s.sim->last().stopped;
      s.record.distance_to_goal = s.world->navmesh().GeodesicDistance(s.sim->pose().position, s.ep->goal());
      s.record.success = s.record.stopped && s.record.distance_to_goal < 3.0f;
      s.active = false;
      LAW_RETURN_IF_ERROR(sink(std::move(s.record)));
      ++finished;
      progress.Add();
      if (started < count) LAW_RETURN_IF_ERROR(start(k));
    }
  }
  progress.Finish();
  return Status::Ok();
}

}  // namespace law::actor
