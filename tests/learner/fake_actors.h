// In-memory actors for the learner's ingest thread: what a test sends
// (trajectories with the actor their writer speaks for, status, evaluation
// results) is taken at the IngestLoop's next round, as samples are off DDS;
// what the loop writes back (acks, control) is recorded for the test to read.
// The test thread and the ingest thread share it under one lock.
#pragma once

#include <chrono>
#include <deque>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "common/core/clock.h"
#include "common/store/trajectory.h"
#include "learner/actor_channel.h"

namespace law::learner::testing {

class FakeActors : public ActorChannel {
 public:
  struct Acked {
    uint32_t actor = 0;
    store::DurableSeqs durable;
  };
  struct Controlled {
    wire::Command phase;
    int iteration;
    uint64_t policy_version;
  };

  // ---- the test's side (any thread)
  // Record `r` as a sample whose writer's partition names `writer_actor`.
  void SendTrajectory(const store::TrajectoryRecord& r, std::optional<uint32_t> writer_actor) {
    std::lock_guard lock(mu_);
    trajectories_.push_back({r.actor_id, r.run_id, r.seq, r.policy_version, store::EncodeTrajectory(r), writer_actor});
  }
  void SendStatus(const law_wire_ActorStatus& s, bool speaks = true) {
    std::lock_guard lock(mu_);
    statuses_.push_back({s, speaks});
  }
  // The sample's split points into `split`, kept here.
  void SendEval(law_wire_EvalResult e, const std::string& split, bool speaks = true) {
    std::lock_guard lock(mu_);
    evals_.push_back({e, split, speaks});
  }
  std::vector<Acked> acks() const {
    std::lock_guard lock(mu_);
    return acks_;
  }
  std::vector<Controlled> controls() const {
    std::lock_guard lock(mu_);
    return controls_;
  }
  // The newest ack to `actor`, if any.
  std::optional<store::DurableSeqs> AckOf(uint32_t actor) const {
    std::lock_guard lock(mu_);
    for (auto it = acks_.rbegin(); it != acks_.rend(); ++it)
      if (it->actor == actor) return it->durable;
    return std::nullopt;
  }
  // Everything sent has been taken.
  bool drained() const {
    std::lock_guard lock(mu_);
    return trajectories_.empty() && statuses_.empty() && evals_.empty() && taking_ == 0;
  }
  bool WaitUntil(const std::function<bool(const FakeActors&)>& done, double timeout_s = 30) const {
    const auto t0 = core::SteadyClock::now();
    while (!done(*this)) {
      if (core::SecondsSince(t0) > timeout_s) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return true;
  }

  // ---- the ingest thread's side
  core::Result<int> TakeTrajectories(const TrajectoryFn& fn) override {
    std::deque<Trajectory> batch;
    {
      std::lock_guard lock(mu_);
      batch.swap(trajectories_);
      ++taking_;
    }
    if (!batch.empty()) {
      std::vector<wire::TrajectoryView> views;
      std::vector<std::optional<uint32_t>> who;
      for (const auto& t : batch) {
        views.push_back({t.actor_id, t.run_id, t.seq, t.policy_version, 0, t.bytes});
        who.push_back(t.writer_actor);
      }
      fn(views, who, {});
    }
    std::lock_guard lock(mu_);
    --taking_;
    return static_cast<int>(batch.size());
  }
  core::Result<int> TakeStatus(const StatusFn& fn, const UnparsedFn&) override {
    auto taken = Take(statuses_);
    for (const auto& [s, speaks] : taken) fn(s, {core::SteadyClock::now(), speaks});
    Done();
    return static_cast<int>(taken.size());
  }
  core::Result<int> TakeEvals(const EvalFn& fn, const UnparsedFn&) override {
    auto taken = Take(evals_);
    for (auto& e : taken) {
      e.sample.split = e.split.data();
      fn(e.sample, {core::SteadyClock::now(), e.speaks});
    }
    Done();
    return static_cast<int>(taken.size());
  }
  void Wait(double seconds) override {
    std::this_thread::sleep_for(std::chrono::duration<double>(std::min(seconds, 0.01)));
  }
  void Wake() override {}
  void Ack(uint32_t actor, const store::DurableSeqs& durable) override {
    std::lock_guard lock(mu_);
    acks_.push_back({actor, durable});
  }
  core::Status Control(wire::Command phase, int iteration, uint64_t policy_version) override {
    std::lock_guard lock(mu_);
    controls_.push_back({phase, iteration, policy_version});
    return core::Status::Ok();
  }

 private:
  struct Trajectory {
    uint32_t actor_id;
    uint64_t run_id, seq, policy_version;
    std::string bytes;
    std::optional<uint32_t> writer_actor;
  };
  struct Eval {
    law_wire_EvalResult sample;
    std::string split;
    bool speaks;
  };
  template <class T>
  std::deque<T> Take(std::deque<T>& q) {
    std::lock_guard lock(mu_);
    ++taking_;
    return std::exchange(q, {});
  }
  void Done() {
    std::lock_guard lock(mu_);
    --taking_;
  }

  mutable std::mutex mu_;
  std::deque<Trajectory> trajectories_;
  std::deque<std::pair<law_wire_ActorStatus, bool>> statuses_;
  std::deque<Eval> evals_;
  int taking_ = 0;  // takes under way (what they took is not yet handled)
  std::vector<Acked> acks_;
  std::vector<Controlled> controls_;
};

}  // namespace law::learner::testing
