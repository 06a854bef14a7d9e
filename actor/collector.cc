#include "actor/collector.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <mutex>

#include "common/core/clock.h"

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

namespace {

class Timer {
 public:
  explicit Timer(double* sink) : sink_(sink), t0_(std::chrono::steady_clock::now()) {}
  ~Timer() { *sink_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count(); }

 private:
  double* sink_;
  std::chrono::steady_clock::time_point t0_;
};

sim::SimConfig SensorConfig(int depth_size, int rgb_size, int max_steps) {
  sim::SimConfig c;
  c.camera.width = c.camera.height = rgb_size;
  c.depth_size = depth_size;
  c.max_steps = max_steps;
  return c;
}

}  // namespace

// One environment slot: the episode running in it, its oracles and its record so far.
struct Collector::Slot {
  const episodes::Episode* ep = nullptr;
  std::shared_ptr<const sim::World> world;
  std::unique_ptr<oracle::Oracle> oracle, oracle2;
  store::TrajectoryRecord record;
  core::Rng mix_rng{0};  // beta coin flips of this episode
  double beta = 1;
  int prev_action = -1;
  int label = 0, label2 = -1;
  float start_geodesic = 1;
  float to_goal = 0;  // geodesic(pose, goal) at the labelled step: the oracles' and the progress target's
  Status status;
  bool active = false;
  // Drawn but not yet started: its oracles are made and its simulator reset at the
  // start of the slot's next step on the pool (not serially on the driving thread).
  bool starting = false;
  oracle::OracleSpec spec;
  std::optional<oracle::OracleSpec> spec2;  // "A+B": both label every state
  const episodes::GroundTruth* gt = nullptr;
  // This step's seconds on the pool in its label, record and step (0: not run).
  std::array<double, 3> part_seconds{};
  int steps = 0;  // environment steps it took in this Step()
};

Collector::Collector(const eval::SplitWorlds& split, policy::ActingPolicy* policy, int depth_size, int rgb_size,
                     const CollectorOptions& options)
    : split_(split),
      policy_(policy),
      opt_(options),
      env_(std::max(1, options.envs), SensorConfig(depth_size, rgb_size, options.max_steps), options.threads) {
  for (int k = 0; k < env_.num_envs(); ++k) slots_.push_back(std::make_unique<Slot>());
  if (policy_) policy_->ResetStates(env_.num_envs());
}

Collector::~Collector() = default;

Status Collector::Begin(IterationPlan plan) {
  if (split_.split.data.episodes.empty()) return Status::InvalidArgument("no episodes to collect from");
  if (plan.beta < 1.0 && !policy_) return Status::InvalidArgument("beta {} < 1 needs a policy", plan.beta);
  plan_ = std::move(plan);
  begun_ = true;
  draining_ = false;
  next_draw_ = 0;
  policy_version_ = plan_.policy_version;
  sample_rng_ = core::Rng(core::DeriveSeed(opt_.seed, "policy-sample", {opt_.actor_id, uint64_t(plan_.iteration)}));
  for (int k = 0; k < env_.num_envs(); ++k)
    if (!slots_[k]->active) LAW_RETURN_IF_ERROR(StartNext(k));
  return Status::Ok();
}

const episodes::Episode& Collector::DrawEpisode(uint64_t draw) {
  const auto& eps = split_.split.data.episodes;
  const uint64_t pass = draw / eps.size();  // draw: the global index
  if (pass != order_pass_) {
    core::Rng rng(core::DeriveSeed(opt_.seed, "episode-order", {opt_.actor_id, pass}));
    order_.resize(eps.size());
    for (size_t i = 0; i < order_.size(); ++i) order_[i] = i;
    for (size_t i = order_.size(); i > 1; --i)
      std::swap(order_[i - 1], order_[rng.UniformInt(0, static_cast<int64_t>(i) - 1)]);
    order_pass_ = pass;
  }
  return eps[order_[draw % eps.size()]];
}

// Draws slot k's next episode (serial: the draw order, the episode's metadata and
// the policy's instruction encoding); MakeOracles and ResetSlot start it on the pool.
Status Collector::StartNext(int k) {
  Slot& s = *slots_[k];
  s.active = s.starting = false;
  while (plan_.skip.count(plan_.first_draw + next_draw_)) ++next_draw_;
  if (draining_ || (plan_.episodes >= 0 && next_draw_ >= static_cast<uint64_t>(plan_.episodes))) return Status::Ok();
  const uint64_t draw = plan_.first_draw + next_draw_++;
  s.ep = &DrawEpisode(draw);
  const auto& sup = plan_.supervision;
  s.mix_rng = core::Rng(core::DeriveSeed(opt_.seed, "beta-mix", {opt_.actor_id, draw}));
  s.beta = plan_.beta;
  LAW_ASSIGN_OR_RETURN(s.world, split_.worlds->Get(s.ep->scene_id));
  s.gt = split_.split.Gt(s.ep->episode_id);
  s.spec = sup.first;
  if (sup.mix == Supervision::Mix::kEither && s.mix_rng.Bernoulli(0.5)) s.spec = *sup.second;
  s.spec2.reset();
  if (sup.mix == Supervision::Mix::kBoth) s.spec2 = *sup.second;
  for (oracle::OracleSpec* spec : {&s.spec, s.spec2 ? &*s.spec2 : nullptr})
    if (spec) {
      spec->stop_radius = opt_.stop_radius;
      spec->lookahead = opt_.law_lookahead;
    }
  s.oracle.reset();
  s.oracle2.reset();
  s.record = store::TrajectoryRecord{};
  s.record.episode_id = s.ep->episode_id;
  s.record.scene_id = s.ep->scene_id;
  s.record.instruction_tokens = s.ep->instruction_tokens;
  s.record.depth_size = env_.config().depth_size;
  s.record.rgb_size = env_.config().camera.width;
  s.record.policy_version = policy_version_;
  s.record.beta = static_cast<float>(plan_.beta);
  s.record.actor_id = opt_.actor_id;
  s.record.run_id = opt_.run_id;
  s.record.seq = draw;
  s.record.oracle = s.spec.Name() + (s.spec2 ? "+" + s.spec2->Name() : "");
  s.record.dagger_iteration = plan_.iteration;
  s.prev_action = -1;
  s.active = s.starting = true;
  // At beta 1 the expert takes every action: the policy never acts in this episode,
  // so its instruction is not encoded (a tenth of an actor's time in teacher forcing).
  if (policy_ && s.beta < 1.0) LAW_RETURN_IF_ERROR(policy_->StartEpisode(k, s.ep->instruction_tokens));
  return Status::Ok();
}

// Starting slot k's drawn episode, on the pool (each touches only slot k): its
// oracles; its simulator at the start pose, with the first view rendered.
Status Collector::MakeOracles(int k) {
  Slot& s = *slots_[k];
  LAW_ASSIGN_OR_RETURN(s.oracle, oracle::MakeOracle(s.spec, s.world->navmesh(), *s.ep, s.gt));
  if (s.spec2) {
    LAW_ASSIGN_OR_RETURN(s.oracle2, oracle::MakeOracle(*s.spec2, s.world->navmesh(), *s.ep, s.gt));
  }
  return Status::Ok();
}

Status Collector::ResetSlot(int k) {
  Slot& s = *slots_[k];
  s.starting = false;
  LAW_RETURN_IF_ERROR(env_.Reset(k, s.world, {s.ep->start_position, s.ep->StartQuat()}));
  s.start_geodesic = std::max(1e-3f, s.world->navmesh().GeodesicDistance(env_.sim(k).pose().position, s.ep->goal()));
  return Status::Ok();
}

bool Collector::idle() const { return running() == 0; }

int Collector::running() const {
  int n = 0;
  for (const auto& s : slots_) n += s->active;
  return n;
}

Status Collector::Step(std::vector<store::TrajectoryRecord>* finished, int* steps_taken) {
  if (!begun_) return Status::InvalidArgument("collector: Step before Begin");
  const int K = env_.num_envs();
  std::vector<int> envs;
  for (int k = 0; k < K; ++k)
    if (slots_[k]->active) envs.push_back(k);
  if (envs.empty()) return Status::Ok();
  // The slots whose episode may take the policy's action (beta < 1; a slot still
  // finishing a beta-1 episode of the previous plan has no episode started in it).
  std::vector<int> acting;
  if (policy_)
    for (int k : envs)
      if (slots_[k]->beta < 1.0) acting.push_back(k);
  std::vector<int> policy_action(K, -1);
  // Per slot, each part of its step on the pool (each worker writes only its own
  // slots): the oracle's label of the state (its view is already rendered); the
  // mix and the record; the simulator's step and the new view. Without a policy
  // to ask, all three run in one pass over the pool; otherwise the batched forward
  // pass comes between the labels and the rest.
  auto label = [&](int k) {
    Slot& s = *slots_[k];
    const auto& pose = env_.sim(k).pose();
    s.to_goal = s.world->navmesh().GeodesicDistance(pose.position, s.ep->goal());
    auto a = s.oracle->Label(pose, s.to_goal);
    s.status = a.ok() ? Status::Ok() : a.status();
    if (!a.ok()) return false;
    s.label = static_cast<int>(*a);
    s.label2 = -1;
    if (s.oracle2) {
      auto b = s.oracle2->Label(pose, s.to_goal);
      s.status = b.ok() ? Status::Ok() : b.status();
      if (b.ok()) s.label2 = static_cast<int>(*b);
    }
    return s.status.ok();
  };
  // Records slot k's step; returns the action it takes.
  auto record = [&](int k) {
    Slot& s = *slots_[k];
    const bool expert = policy_action[k] < 0 || s.mix_rng.Uniform() < s.beta;
    const int a = expert ? s.label : policy_action[k];
    store::StepRecord step;
    step.depth.resize(env_.depth_pixels());
    const float* depth = env_.depth(k);
    for (size_t i = 0; i < step.depth.size(); ++i) step.depth[i] = store::QuantizeDepth(depth[i]);
    step.rgb.assign(env_.rgb(k), env_.rgb(k) + env_.rgb_pixels() * 3);
    step.prev_action = s.prev_action;
    step.oracle_action = s.label;
    step.oracle_action_2 = s.label2;
    step.taken_action = a;
    step.pose = env_.sim(k).pose();
    const float g = s.to_goal;  // the pose has not moved since its label
    step.progress = std::isfinite(g) ? std::clamp(1.0f - g / s.start_geodesic, 0.0f, 1.0f) : 0.0f;
    s.record.steps.push_back(std::move(step));
    s.prev_action = a;
    return static_cast<sim::Action>(a);
  };
  // One step of slot k on the pool: the start of its episode if it was just drawn,
  // then its label and/or the rest. Returns whether it may take another step in
  // this pass (its episode goes on and nothing failed).
  auto one = [&](int k, bool with_label, bool with_rest) {
    Slot& s = *slots_[k];
    auto t = core::SteadyClock::now();
    auto lap = [&](int part) {
      const auto now = core::SteadyClock::now();
      s.part_seconds[part] += std::chrono::duration<double>(now - t).count();
      t = now;
    };
    if (s.starting) {  // drawn at the end of the last step (or by Begin): start it here
      s.status = MakeOracles(k);
      lap(0);
      if (s.status.ok()) s.status = ResetSlot(k);
      lap(2);
      if (!s.status.ok()) return false;
    }
    if (with_label) {
      const bool ok = label(k);
      lap(0);
      if (!ok) return false;
    }
    if (!with_rest) return false;
    const sim::Action a = record(k);
    lap(1);
    s.status = env_.StepOne(k, a);
    lap(2);
    ++s.steps;
    return s.status.ok() && !env_.outcome(k).done;
  };
  // A pass over the pool: one step of every running slot, or (`steps` > 1) up to
  // `steps` steps of each, scheduled slot by slot from a queue so that no thread
  // waits while a slot with steps left is free; a slot whose episode ends then
  // hands its record over and draws its next episode at once (under the queue's
  // lock), when the plan's beta is 1 (nothing for the policy to start). Which slot
  // gets which draw then depends on the threads' timing, the records do not: at
  // beta 1 a record is a function of its draw. Its wall time is shared between
  // label, record and render_step in the proportion of the time the slots spent on each.
  const bool draw_in_pass = plan_.beta >= 1.0;  // (Begin refuses beta < 1 without a policy)
  auto pass = [&](bool with_label, bool with_rest, int steps) -> Status {
    const auto t0 = core::SteadyClock::now();
    for (int k : envs) {
      slots_[k]->part_seconds = {0, 0, 0};
      slots_[k]->steps = 0;
    }
    if (steps <= 1) {
      env_.ForEach([&](int k) {
        if (slots_[k]->active) one(k, with_label, with_rest);
      });
    } else {
      std::mutex mu;
      std::deque<int> ready(envs.begin(), envs.end());
      env_.ForEach([&](int) {
        for (;;) {
          int k;
          {
            std::lock_guard<std::mutex> lock(mu);
            if (ready.empty()) return;  // every slot left is on another thread
            k = ready.front();
            ready.pop_front();
          }
          bool more = one(k, with_label, with_rest);
          Slot& s = *slots_[k];
          std::lock_guard<std::mutex> lock(mu);
          if (!more && draw_in_pass && s.status.ok() && env_.outcome(k).done) {
            Finish(k, finished);
            s.status = StartNext(k);
            more = s.status.ok() && s.active;
          }
          if (more && s.steps < steps) ready.push_back(k);
        }
      });
    }
    const double wall = core::SecondsSince(t0);
    std::array<double, 3> parts{};
    for (int k : envs)
      for (int i = 0; i < 3; ++i) parts[i] += slots_[k]->part_seconds[i];
    const double sum = parts[0] + parts[1] + parts[2];
    if (sum > 0) {
      times_.label += wall * parts[0] / sum;
      times_.record += wall * parts[1] / sum;
      times_.render_step += wall * parts[2] / sum;
    }
    for (int k : envs)
      if (!slots_[k]->status.ok()) return slots_[k]->status.WithContext("episode " + slots_[k]->ep->episode_id);
    return Status::Ok();
  };
  LAW_RETURN_IF_ERROR(
      pass(/*with_label=*/true, /*with_rest=*/acting.empty(), acting.empty() ? opt_.steps_per_pass : 1));
  if (!acting.empty()) {
    {
      Timer t(&times_.inference);
      std::vector<const float*> d;
      std::vector<const uint8_t*> c;
      std::vector<int> prev;
      for (int k : acting) {
        d.push_back(env_.depth(k));
        c.push_back(env_.rgb(k));
        prev.push_back(slots_[k]->prev_action);
      }
      LAW_ASSIGN_OR_RETURN(auto acts, policy_->Act(acting, d, c, prev, opt_.sample_actions, &sample_rng_));
      for (size_t i = 0; i < acting.size(); ++i) policy_action[acting[i]] = acts[i];
    }
    LAW_RETURN_IF_ERROR(pass(/*with_label=*/false, /*with_rest=*/true, 1));
  }
  if (steps_taken) {
    *steps_taken = 0;
    for (int k : envs) *steps_taken += slots_[k]->steps;
  }
  for (int k : envs) {
    Slot& s = *slots_[k];
    if (!s.active || s.starting || !env_.outcome(k).done) continue;  // running, or already drawn again
    Finish(k, finished);
    LAW_RETURN_IF_ERROR(StartNext(k));
  }
  return Status::Ok();
}

void Collector::Finish(int k, std::vector<store::TrajectoryRecord>* finished) {
  Slot& s = *slots_[k];
  s.record.stopped = env_.outcome(k).stopped;
  s.record.distance_to_goal = s.world->navmesh().GeodesicDistance(env_.sim(k).pose().position, s.ep->goal());
  s.record.success = s.record.stopped && s.record.distance_to_goal < opt_.success_distance;
  finished->push_back(std::move(s.record));
}

CollectorOptions CollectorOptionsFrom(const config::TrainConfig& c) {
  CollectorOptions o;
  o.envs = c.envs;
  o.threads = c.threads;
  o.max_steps = c.max_steps;
  o.stop_radius = c.stop_radius;
  o.law_lookahead = c.law_lookahead;
  o.sample_actions = c.sample_actions;
  o.seed = c.seed;
  return o;
}

}  // namespace law::actor
