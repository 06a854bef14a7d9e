// An in-memory learner channel: what a test says the learner sends (control,
// weights, acks) arrives at the actor's next Poll, as samples arrive off DDS;
// what the actor writes (trajectories, status, evaluations) is recorded for the
// test to read. The test thread and the actor's threads share it under one lock.
#pragma once

#include <chrono>
#include <condition_variable>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "actor/learner_channel.h"
#include "common/core/clock.h"

namespace law::actor::testing {

class FakeLearner : public LearnerChannel {
 public:
  struct Written {
    uint64_t run_id = 0, seq = 0, sent_to = 0;  // sent_to: the learner incarnation of the control at the time
    Outbox::Entry entry;
  };
  struct Reported {
    ActorReport report;
    size_t outbox = 0;
  };

  // ---- the test's side (any thread)
  void SendControl(const Control& c) {
    std::lock_guard lock(mu_);
    inbox_control_ = c;
  }
  void SendWeights(const Weights& w) {
    std::lock_guard lock(mu_);
    inbox_weights_ = w;
  }
  void SendAck(const AckState& a) {
    std::lock_guard lock(mu_);
    inbox_ack_ = a;
  }
  std::vector<Written> written() const {
    std::lock_guard lock(mu_);
    return written_;
  }
  std::vector<Reported> reports() const {
    std::lock_guard lock(mu_);
    return reports_;
  }
  std::vector<EvalReport> evals() const {
    std::lock_guard lock(mu_);
    return evals_;
  }
  // Waits (up to `timeout_s`) until `done` holds of this channel; false on timeout.
  bool WaitUntil(const std::function<bool(const FakeLearner&)>& done, double timeout_s = 60) const {
    const auto t0 = core::SteadyClock::now();
    while (!done(*this)) {
      if (core::SecondsSince(t0) > timeout_s) return false;
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    return true;
  }
  // The newest report, if any.
  std::optional<Reported> last_report() const {
    std::lock_guard lock(mu_);
    if (reports_.empty()) return std::nullopt;
    return reports_.back();
  }

  // ---- the actor's side (its main thread; WriteTrajectory: its sending thread)
  core::Status Poll(Outbox* outbox) override {
    std::lock_guard lock(mu_);
    if (inbox_control_) control_ = std::exchange(inbox_control_, std::nullopt);
    if (inbox_weights_) {
      if (taken_ != inbox_weights_->version) pending_ = inbox_weights_;
      inbox_weights_.reset();
    }
    if (inbox_ack_) {
      ack_ = *std::exchange(inbox_ack_, std::nullopt);
      if (outbox) outbox->OnAck(ack_.durable);
    }
    seen_incarnation_ = control_ ? control_->incarnation : 0;
    return core::Status::Ok();
  }
  const std::optional<Control>& control() const override { return control_; }
  bool has_pending_weights() const override { return pending_.has_value(); }
  std::optional<Weights> TakePendingWeights() override {
    if (pending_) taken_ = pending_->version;
    return std::exchange(pending_, std::nullopt);
  }
  const AckState& ack() const override { return ack_; }
  core::Status Resend(Outbox& outbox, double resend_seconds) override {
    if (!control_) return core::Status::Ok();
    return outbox.Resend(
        control_->incarnation, resend_seconds, core::SteadyClock::now(),
        [&](uint64_t seq, const Outbox::Entry& e) { return WriteTrajectory(control_->run_id, seq, e); });
  }
  core::Status WriteTrajectory(uint64_t run_id, uint64_t seq, const Outbox::Entry& e) const override {
    std::lock_guard lock(mu_);
    written_.push_back({run_id, seq, seen_incarnation_, e});
    return core::Status::Ok();
  }
  core::Status PublishEval(const EvalReport& e) override {
    std::lock_guard lock(mu_);
    evals_.push_back(e);
    return core::Status::Ok();
  }
  void Report(const ActorReport& r, const Outbox* outbox) override {
    std::lock_guard lock(mu_);
    reports_.push_back({r, outbox ? outbox->size() : 0});
  }
  double Wait(double seconds) override {
    const double s = std::min(seconds, 0.01);
    std::this_thread::sleep_for(std::chrono::duration<double>(s));
    return s;
  }
  const std::string& run_name() const override { return run_name_; }

 private:
  mutable std::mutex mu_;
  std::optional<Control> inbox_control_;
  std::optional<Weights> inbox_weights_;
  std::optional<AckState> inbox_ack_;
  mutable std::vector<Written> written_;
  std::vector<Reported> reports_;
  std::vector<EvalReport> evals_;
  uint64_t seen_incarnation_ = 0;

  // The actor's view (its main thread only).
  std::optional<Control> control_;
  std::optional<Weights> pending_;
  std::optional<uint64_t> taken_;
  AckState ack_;
  const std::string run_name_ = "fake";
};

}  // namespace law::actor::testing
