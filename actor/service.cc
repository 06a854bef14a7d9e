#include "actor/service.h"

#include <algorithm>
#include <chrono>
#include <filesystem>
#include <future>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <thread>

#include "actor/collector.h"
#include "actor/policy_agent.h"
#include "common/core/clock.h"
#include "common/core/crash_point.h"
#include "common/core/fileio.h"
#include "common/core/log.h"
#include "common/core/process.h"
#include "common/core/rng.h"
#include "common/monitor/metrics_log.h"
#include "common/wire/dds.h"

namespace law::actor {

using core::Result;
using core::Status;
using Clock = core::SteadyClock;

namespace {

enum Phase : uint8_t { kCollect = 0, kPause = 1, kStop = 2 };
enum State : uint8_t {
  kWaitLearner = 0,
  kWaitWeights = 1,
  kCollecting = 2,
  kPaused = 3,
  kFlushing = 4,
  kStopped = 5,
  kEvaluating = 6
};
const char* StateName(uint8_t s) {
  static const char* names[] = {
      "waiting for learner", "waiting for weights", "collecting", "paused", "flushing", "stopped", "evaluating"};
  return s < 7 ? names[s] : "?";
}

// The learner's run control, copied out of its DDS sample.
struct Control {
  uint64_t run_id = 0, incarnation = 0, policy_version = 0;
  int iteration = 0, iterations = 0;
  double beta = 1;
  std::string supervision;
  uint8_t phase = kCollect;
  bool async = false;
};

struct Weights {
  uint64_t version = 0;
  uint32_t crc = 0;
  std::string config_json, state;
};

// A trajectory kept until the learner says it is durable.
struct OutboxEntry {
  std::string bytes;
  uint32_t iteration = 0;
  uint64_t policy_version = 0;
  Clock::time_point sent;
  uint64_t sent_to = 0;  // learner incarnation it was last sent to
};

class Actor {
 public:
  Actor(const learner::TrainConfig& cfg, const ActorOptions& opt) : cfg_(cfg), opt_(opt) {}
  Status Run();

 private:
  Status Open();
  Status Poll();
  Status ApplyWeights();
  Status Publish(uint64_t seq, OutboxEntry& e);
  Status Resend();
  void Tick();
  Status Collect();
  Status Flush();
  Status StepAndSend();
  Status Evaluate();
  void Wait(double seconds);

  learner::TrainConfig cfg_;
  ActorOptions opt_;
  std::shared_ptr<spdlog::logger> log_;
  uint64_t incarnation_ = core::RandomId();

  std::unique_ptr<wire::Participant> pp_;
  std::optional<wire::Reader<law_wire_Control>> control_in_;
  std::optional<wire::Reader<law_wire_Weights>> weights_in_;
  std::optional<wire::Reader<law_wire_Ack>> ack_in_;
  std::optional<wire::Writer<law_wire_Trajectory>> traj_out_;
  std::optional<wire::Writer<law_wire_ActorStatus>> status_out_;
  std::optional<wire::Writer<law_wire_EvalResult>> eval_out_;
  std::optional<wire::WaitSet> ws_;

  std::optional<Control> control_;
  std::optional<Weights> pending_;  // newest weights not yet applied
  Weights applied_;
  bool have_weights_ = false;
  // This actor's durable seqs, from the learner's acks.
  uint64_t ack_incarnation_ = 0, watermark_ = 0;
  std::set<uint64_t> above_;

  std::map<uint64_t, OutboxEntry> outbox_;
  bool blocked_ = false;  // the last trajectory write timed out
  Clock::time_point blocked_at_;
  uint64_t outbox_bytes_ = 0;

  std::optional<eval::SplitWorlds> split_;
  std::unique_ptr<policy::ActingPolicy> policy_;
  std::unique_ptr<Collector> collector_;
  int plan_iteration_ = -1;
  uint8_t state_ = kWaitLearner;
  uint64_t steps_ = 0, episodes_ = 0;
  double waiting_ = 0;  // seconds spent waiting (no learner, weights, paused, back-pressure)

  // Status interval.
  Clock::time_point tick_ = Clock::now(), last_wait_log_ = Clock::now();
  uint64_t tick_steps_ = 0;
  CollectorTimes tick_times_;
  double tick_waiting_ = 0;
  // The newest status as JSON, for the metrics log's thread.
  std::mutex status_mu_;
  nlohmann::json status_json_ = nlohmann::json::object();
  std::unique_ptr<monitor::MetricsLog> metrics_;
};

Status Actor::Open() {
  log_ = core::Logger(opt_.eval_split.empty() ? fmt::format("actor-{}", opt_.actor_id)
                                              : fmt::format("eval-{}", opt_.actor_id));
  if (opt_.run_name.empty()) {
    if (opt_.run_dir.empty()) return Status::InvalidArgument("law-actor: give --run NAME or --run-dir DIR");
    opt_.run_name = wire::RunNameFrom(std::filesystem::path(opt_.run_dir).filename());
  }
  LAW_RETURN_IF_ERROR(wire::CheckRunName(opt_.run_name));
  const std::string split = opt_.eval_split.empty() ? cfg_.split : opt_.eval_split;
  LAW_ASSIGN_OR_RETURN(eval::SplitWorlds sw, eval::OpenSplit(cfg_.dataset_dir, split, cfg_.scenes_dir));
  split_ = std::move(sw);
  if (!opt_.eval_split.empty() && opt_.eval_episodes > 0 &&
      static_cast<size_t>(opt_.eval_episodes) < split_->split.data.episodes.size())
    split_->split.data.episodes.resize(opt_.eval_episodes);  // the split's first N: the same ones every version
  if (!opt_.run_dir.empty()) {
    const std::string path =
        fmt::format("{}/metrics/{}-{}.jsonl", opt_.run_dir, opt_.eval_split.empty() ? "actor" : "eval", opt_.actor_id);
    LAW_ASSIGN_OR_RETURN(metrics_, monitor::MetricsLog::Start(path, [this] {
                           std::lock_guard lock(status_mu_);
                           return status_json_;
                         }));
  }
  LAW_ASSIGN_OR_RETURN(pp_, wire::Participant::Create(opt_.domain, opt_.run_name));
  LAW_ASSIGN_OR_RETURN(control_in_, wire::Reader<law_wire_Control>::Create(*pp_));
  LAW_ASSIGN_OR_RETURN(weights_in_, wire::Reader<law_wire_Weights>::Create(*pp_));
  LAW_ASSIGN_OR_RETURN(ack_in_, wire::Reader<law_wire_Ack>::Create(*pp_));
  // In this actor's own partition: the learner refuses samples whose writer's
  // partition does not name the actor they claim to come from.
  const std::string mine = wire::ActorPartition(opt_.actor_id);
  LAW_ASSIGN_OR_RETURN(traj_out_, wire::Writer<law_wire_Trajectory>::Create(*pp_, mine));
  LAW_ASSIGN_OR_RETURN(status_out_, wire::Writer<law_wire_ActorStatus>::Create(*pp_, mine));
  LAW_ASSIGN_OR_RETURN(eval_out_, wire::Writer<law_wire_EvalResult>::Create(*pp_, mine));
  LAW_ASSIGN_OR_RETURN(ws_, wire::WaitSet::Create(*pp_));
  LAW_RETURN_IF_ERROR(ws_->Attach(*control_in_));
  LAW_RETURN_IF_ERROR(ws_->Attach(*weights_in_));
  LAW_RETURN_IF_ERROR(ws_->Attach(*ack_in_));
  log_->info("{} on run '{}' ({} episodes of {}/{}); waiting for the learner on {}",
             opt_.eval_split.empty() ? "collecting" : "evaluating", opt_.run_name, split_->split.data.episodes.size(),
             cfg_.dataset_dir, split, wire::TopicName(opt_.run_name, wire::Topic::kControl));
  return Status::Ok();
}

Status Actor::Poll() {
  Status err;
  auto c = control_in_->Take([&](const law_wire_Control& s) {
    if (s.wire_version != wire::kWireVersion) {
      err =
          Status::InvalidArgument("learner speaks wire version {}, this actor {}", s.wire_version, wire::kWireVersion);
      return;
    }
    Control c;
    c.run_id = s.run_id;
    c.incarnation = s.learner_incarnation;
    c.iteration = static_cast<int>(s.iteration);
    c.iterations = static_cast<int>(s.iterations);
    c.beta = s.beta;
    c.supervision = s.supervision;
    c.policy_version = s.policy_version;
    c.phase = s.phase;
    c.async = s.async_mode;
    if (!control_ || control_->incarnation != c.incarnation)
      log_->info("learner {:016x} of run {:016x}: iteration {}, phase {}", c.incarnation, c.run_id, c.iteration,
                 c.phase);
    control_ = c;
  });
  LAW_RETURN_IF_ERROR(err);
  auto w = weights_in_->Take([&](const law_wire_Weights& s) {
    if (control_ && s.run_id != control_->run_id) return;
    Weights x;
    x.version = s.version;
    x.crc = s.state_crc;
    x.config_json = s.policy_config_json;
    x.state.assign(wire::View(s.state));
    if (core::Crc32(x.state) != x.crc) {
      log_->warn("weights version {}: CRC {:08x} does not match the sample's {:08x}; ignored", x.version,
                 core::Crc32(x.state), x.crc);
      return;
    }
    if (!have_weights_ || x.version != applied_.version) pending_ = std::move(x);
  });
  auto a = ack_in_->Take([&](const law_wire_Ack& s) {
    if (s.actor_id != opt_.actor_id || (control_ && s.run_id != control_->run_id)) return;
    ack_incarnation_ = s.learner_incarnation;
    watermark_ = s.watermark;
    above_.clear();
    above_.insert(s.above._buffer, s.above._buffer + s.above._length);
    for (auto it = outbox_.begin(); it != outbox_.end();) {
      if (it->first < watermark_ || above_.count(it->first)) {
        outbox_bytes_ -= it->second.bytes.size();
        it = outbox_.erase(it);
      } else {
        ++it;
      }
    }
  });
  for (auto* r : {&c, &w, &a})
    if (!r->ok()) return r->status();
  return Status::Ok();
}

Status Actor::ApplyWeights() {
  if (!pending_) return Status::Ok();
  Weights w = std::move(*pending_);
  pending_.reset();
  if (!policy_) {
    LAW_ASSIGN_OR_RETURN(auto pcfg, policy::PolicyConfig::FromJson(w.config_json));
    if (opt_.eval_split.empty()) {
      LAW_ASSIGN_OR_RETURN(auto p, policy::Policy::Create(pcfg, 0));
      policy_ = std::move(p);
      CollectorOptions co;
      co.envs = cfg_.envs;
      co.threads = cfg_.threads;
      co.max_steps = cfg_.max_steps;
      co.seed = cfg_.seed;
      co.actor_id = opt_.actor_id;
      co.run_id = control_->run_id;
      collector_ = std::make_unique<Collector>(*split_, policy_.get(), pcfg.depth_size, pcfg.rgb_size, co);
    }
  }
  if (policy_) LAW_RETURN_IF_ERROR(policy_->ImportWeights(w.state).WithContext(fmt::format("weights {}", w.version)));
  if (collector_) collector_->SetPolicyVersion(w.version);
  applied_ = std::move(w);
  have_weights_ = true;
  log_->info("applied weights version {} (crc {:08x})", applied_.version, applied_.crc);
  return Status::Ok();
}

Status Actor::Publish(uint64_t seq, OutboxEntry& e) {
  law_wire_Trajectory s{};
  s.actor_id = opt_.actor_id;
  s.run_id = control_->run_id;
  s.seq = seq;
  s.policy_version = e.policy_version;
  s.iteration = e.iteration;
  s.record = wire::BorrowBytes(e.bytes);
  // After a write timed out (a reader that does not ack: the learner is behind,
  // or dead and not yet expired) nothing more is written for a second; the
  // outbox keeps the trajectories and Resend() tries again.
  if (blocked_ && core::SecondsSince(blocked_at_) < 1.0) return Status::Ok();
  Status st = traj_out_->Write(s);
  blocked_ = st.code() == core::StatusCode::kUnavailable;
  if (blocked_) {
    blocked_at_ = Clock::now();
    return Status::Ok();
  }
  LAW_RETURN_IF_ERROR(st);
  e.sent = Clock::now();
  e.sent_to = control_->incarnation;
  return Status::Ok();
}

// Sends again what the learner has not acked: after resend_seconds, or at once
// to a learner that has restarted since.
Status Actor::Resend() {
  if (!control_ || traj_out_->Matched() == 0) return Status::Ok();
  for (auto& [seq, e] : outbox_) {
    if (blocked_) break;
    if (e.sent_to != control_->incarnation || core::SecondsSince(e.sent) > cfg_.resend_seconds)
      LAW_RETURN_IF_ERROR(Publish(seq, e));
  }
  return Status::Ok();
}

void Actor::Tick() {
  const double dt = core::SecondsSince(tick_);
  if (dt < 1.0) return;
  const CollectorTimes now = collector_ ? collector_->times() : CollectorTimes{};
  auto share = [&](double a, double b) { return static_cast<float>(std::clamp((a - b) / dt, 0.0, 1.0)); };
  law_wire_ActorStatus s{};
  s.actor_id = opt_.actor_id;
  s.wire_version = wire::kWireVersion;
  s.incarnation = incarnation_;
  s.run_id = control_ ? control_->run_id : 0;
  s.eval_actor = !opt_.eval_split.empty();
  s.state = state_;
  s.iteration = static_cast<uint32_t>(std::max(0, plan_iteration_));
  s.policy_version = have_weights_ ? applied_.version : 0;
  s.steps_per_s = (steps_ - tick_steps_) / dt;
  s.steps = steps_;
  s.episodes = episodes_;
  s.outbox = static_cast<uint32_t>(outbox_.size());
  s.outbox_bytes = outbox_bytes_;
  s.share_render = share(now.render_step, tick_times_.render_step);
  s.share_label = share(now.label, tick_times_.label);
  s.share_inference = share(now.inference, tick_times_.inference);
  s.share_waiting = share(waiting_, tick_waiting_);
  s.rss_mb = monitor::ResidentMemoryMb();
  (void)status_out_->Write(s);
  {
    nlohmann::json j = {{"process", fmt::format("{}-{}", s.eval_actor ? "eval" : "actor", opt_.actor_id)},
                        {"actor_id", opt_.actor_id},
                        {"state", StateName(state_)},
                        {"iteration", s.iteration},
                        {"policy_version", s.policy_version},
                        {"weights_crc", fmt::format("{:08x}", have_weights_ ? applied_.crc : 0)},
                        {"steps_per_s", s.steps_per_s},
                        {"episodes", s.episodes},
                        {"outbox", s.outbox},
                        {"outbox_bytes", s.outbox_bytes},
                        {"share_render", s.share_render},
                        {"share_label", s.share_label},
                        {"share_inference", s.share_inference},
                        {"share_waiting", s.share_waiting}};
    std::lock_guard lock(status_mu_);
    status_json_ = std::move(j);
  }
  tick_ = Clock::now();
  tick_steps_ = steps_;
  tick_times_ = now;
  tick_waiting_ = waiting_;
}

// Blocks on the DDS waitset (new control, weights, acks) for up to `seconds`,
// counting the time as waiting.
void Actor::Wait(double seconds) {
  const auto t0 = Clock::now();
  ws_->Wait(seconds);
  waiting_ += core::SecondsSince(t0);
}

Status Actor::Collect() {
  LAW_ASSIGN_OR_RETURN(Supervision sup, ParseSupervision(control_->supervision));
  const bool need_new_plan = plan_iteration_ != control_->iteration;
  if (need_new_plan) {
    // Sync: the iteration's weights first. Async: whatever weights are here.
    if (!control_->async && applied_.version < control_->policy_version) {
      state_ = kWaitWeights;
      Wait(0.1);
      return Status::Ok();
    }
    if (plan_iteration_ < 0) {
      // A (re)started actor continues after what the learner holds of it.
      if (ack_incarnation_ != control_->incarnation) {
        state_ = kWaitLearner;
        if (core::SecondsSince(last_wait_log_) > 5) {
          log_->info("waiting for the learner's ack of actor {}", opt_.actor_id);
          last_wait_log_ = Clock::now();
        }
        Wait(0.1);
        return Status::Ok();
      }
    }
    IterationPlan plan;
    plan.iteration = control_->iteration;
    plan.beta = control_->beta;
    plan.supervision = sup;
    plan.policy_version = applied_.version;
    plan.first_draw = plan_iteration_ < 0 ? watermark_ : collector_->next_draw();
    plan.episodes = -1;
    for (uint64_t s : above_)
      if (s >= plan.first_draw) plan.skip.insert(s);
    LAW_RETURN_IF_ERROR(collector_->Begin(std::move(plan)));
    if (plan_iteration_ < 0)
      log_->info("collecting from draw {} (iteration {}, beta {:.3f}, {}, weights {})", watermark_, control_->iteration,
                 control_->beta, control_->supervision, applied_.version);
    plan_iteration_ = control_->iteration;
  }
  if (control_->phase == kPause) {
    collector_->Drain();
    if (collector_->idle()) {
      state_ = kPaused;
      Wait(0.1);
      return Status::Ok();
    }
  } else if (outbox_bytes_ > cfg_.outbox_bytes) {
    state_ = kWaitLearner;  // back-pressure: nothing more until the learner catches up
    Wait(0.1);
    return Status::Ok();
  }
  state_ = kCollecting;
  return StepAndSend();
}

// One step of every running environment; the episodes it finished go into the
// outbox and onto the wire.
Status Actor::StepAndSend() {
  core::DelayPoint("actor.step");  // LAW_DELAY_AT=actor.step:MS: a slow actor, for tests
  std::vector<store::TrajectoryRecord> finished;
  const int labelled = collector_->running();  // environment steps this Step() records
  LAW_RETURN_IF_ERROR(collector_->Step(&finished));
  steps_ += static_cast<uint64_t>(labelled);
  for (auto& r : finished) {
    ++episodes_;
    OutboxEntry e;
    e.bytes = store::EncodeTrajectory(r);
    e.iteration = static_cast<uint32_t>(r.dagger_iteration);
    e.policy_version = r.policy_version;
    outbox_bytes_ += e.bytes.size();
    auto& slot = outbox_[r.seq] = std::move(e);
    LAW_RETURN_IF_ERROR(Publish(r.seq, slot));
    core::CrashPoint("actor.sent");
  }
  return Status::Ok();
}

// Running episodes finish and are sent; then every trajectory is acked (or 60 s pass).
Status Actor::Flush() {
  state_ = kFlushing;
  if (collector_ && control_) {
    collector_->Drain();
    while (!collector_->idle()) {
      LAW_RETURN_IF_ERROR(StepAndSend());
      LAW_RETURN_IF_ERROR(Poll());
      Tick();
    }
  }
  const auto t0 = Clock::now();
  while (!outbox_.empty() && core::SecondsSince(t0) < 60) {
    LAW_RETURN_IF_ERROR(Poll());
    LAW_RETURN_IF_ERROR(Resend());
    Tick();
    Wait(0.1);
  }
  state_ = kStopped;
  tick_ = Clock::now() - std::chrono::seconds(1);
  Tick();
  if (!outbox_.empty()) {
    log_->warn("exiting with {} trajectories the learner has not acked ({} bytes)", outbox_.size(), outbox_bytes_);
  } else {
    // Every draw below the collector's next one was collected here or found stored.
    const std::string upto =
        plan_iteration_ >= 0 ? fmt::format("; every draw below {} is stored", collector_->next_draw()) : "";
    log_->info("flushed: every trajectory is durable ({} episodes, {} steps{})", episodes_, steps_, upto);
  }
  return Status::Ok();
}

Status Actor::Evaluate() {
  // Runs RunSplit on a worker thread so status keeps flowing; one version at a time.
  std::future<Result<std::map<std::string, double>>> job;
  uint64_t job_version = 0, last_done = 0;
  bool any_done = false;
  const int workers =
      cfg_.threads > 0 ? cfg_.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  while (true) {
    LAW_RETURN_IF_ERROR(Poll());
    Tick();
    if (job.valid() && job.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
      auto r = job.get();
      if (!r.ok()) return r.status().WithContext(fmt::format("evaluating weights {}", job_version));
      auto m = *r;
      law_wire_EvalResult e{};
      e.actor_id = opt_.actor_id;
      e.policy_version = job_version;
      e.run_id = control_->run_id;
      e.iteration = static_cast<uint32_t>(job_version);
      const std::string split = opt_.eval_split;
      e.split = wire::BorrowString(split);
      e.episodes = static_cast<uint32_t>(m["episodes"]);
      e.tl = m["tl"];
      e.ne = m["ne"];
      e.os = m["os"];
      e.sr = m["success"];
      e.spl = m["spl"];
      e.ndtw = m["ndtw"];
      e.sdtw = m["sdtw"];
      e.wa = m["wa"];
      LAW_RETURN_IF_ERROR(eval_out_->Write(e));
      log_->info("weights {} on {} ({} episodes): SR {:.3f} SPL {:.3f} nDTW {:.3f}", job_version, split, e.episodes,
                 e.sr, e.spl, e.ndtw);
      last_done = job_version;
      any_done = true;
    }
    const bool busy = job.valid();
    if (!busy && pending_) LAW_RETURN_IF_ERROR(ApplyWeights());
    const bool stop = core::StopRequested() || (control_ && control_->phase == kStop);
    if (!busy && have_weights_ && applied_.version >= 1 && (!any_done || applied_.version > last_done)) {
      state_ = kEvaluating;
      LAW_ASSIGN_OR_RETURN(auto pcfg, policy::PolicyConfig::FromJson(applied_.config_json));
      LAW_ASSIGN_OR_RETURN(auto pool, PolicyPool::Create(pcfg, applied_.state, workers));
      job_version = applied_.version;
      job = std::async(std::launch::async, [this, pool, workers]() -> Result<std::map<std::string, double>> {
        auto factory = [pool](const sim::World&, const episodes::Episode& ep, const episodes::GroundTruth*) {
          return pool->MakeAgent(ep);
        };
        eval::EvalOptions eo;
        eo.threads = workers;
        eo.max_steps = cfg_.max_steps;
        eo.progress = false;
        LAW_ASSIGN_OR_RETURN(auto results, eval::RunSplit(*split_, factory, eo));
        return eval::Summary(results);
      });
      continue;
    }
    if (!busy) {
      state_ = control_ ? kPaused : kWaitLearner;
      // Done when stopped and the newest weights are evaluated.
      if (stop && !pending_) break;
    } else if (core::StopRequested()) {
      break;  // a signal does not wait for a running evaluation to finish
    }
    Wait(0.2);
  }
  if (job.valid()) job.wait();
  state_ = kStopped;
  tick_ = Clock::now() - std::chrono::seconds(1);
  Tick();
  return Status::Ok();
}

Status Actor::Run() {
  LAW_RETURN_IF_ERROR(Open());
  if (!opt_.eval_split.empty()) return Evaluate();
  while (true) {
    LAW_RETURN_IF_ERROR(Poll());
    Tick();
    if (core::StopRequested()) {
      log_->info("signal: finishing the running episodes and flushing the outbox");
      return Flush();
    }
    if (!control_) {
      state_ = kWaitLearner;
      if (core::SecondsSince(last_wait_log_) > 5) {
        log_->info("waiting for the learner (no run control on {} yet)",
                   wire::TopicName(opt_.run_name, wire::Topic::kControl));
        last_wait_log_ = Clock::now();
      }
      Wait(0.2);
      continue;
    }
    if (control_->phase == kStop) {
      log_->info("the learner stopped the run: flushing");
      return Flush();
    }
    LAW_RETURN_IF_ERROR(Resend());
    LAW_RETURN_IF_ERROR(ApplyWeights());  // between steps, never mid-batch
    if (!have_weights_) {
      state_ = kWaitWeights;
      Wait(0.2);
      continue;
    }
    LAW_RETURN_IF_ERROR(Collect());
  }
}

}  // namespace

Status RunActor(const learner::TrainConfig& config, const ActorOptions& options) {
  Actor actor(config, options);
  return actor.Run();
}

}  // namespace law::actor
