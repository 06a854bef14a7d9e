// What an actor knows of its learner, and what it sends it: the seam between
// the actor's state machines (CollectingActor, EvaluationActor) and the wire.
// LearnerLink is the channel over DDS; tests drive the state machines through
// an in-memory one (tests/actor/fake_learner.h), the way leveldb's Env lets
// its callers run without a file system.
//
// Thread safety: WriteTrajectory may be called from the sending thread; every
// other member from the actor's main thread only.
#pragma once

#include <cstdint>
#include <optional>
#include <string>

#include "actor/outbox.h"
#include "common/core/status.h"
#include "common/metrics/metrics.h"
#include "common/store/durable_seqs.h"
#include "common/wire/protocol.h"

namespace law::policy {
class ActingPolicy;
}  // namespace law::policy

namespace law::actor {

// The learner's run control.
struct Control {
  uint64_t run_id = 0, incarnation = 0, policy_version = 0;
  uint32_t policy_crc = 0;  // the CRC-32 of policy_version's weights
  int iteration = 0, iterations = 0;
  double beta = 1;
  std::string supervision;
  wire::Command phase = wire::Command::kCollect;
  bool async = false;
};

struct Weights {
  uint64_t run_id = 0, version = 0;
  uint32_t crc = 0;
  std::string state;  // the LAWW frame; the policy config is the actor's own, not the sample's
};

// Where the learner says this actor stands.
struct AckState {
  uint64_t incarnation = 0;  // 0: no ack from any learner yet
  store::DurableSeqs durable;
};

// What the actor reports each second.
struct ActorReport {
  wire::ActorState state = wire::ActorState::kWaitLearner;
  uint32_t iteration = 0;
  uint64_t policy_version = 0;
  uint32_t weights_crc = 0;
  uint64_t steps = 0, episodes = 0;
  double steps_per_s = 0;
  float share_render = 0, share_label = 0, share_record = 0, share_inference = 0, share_waiting = 0;
};

// An evaluation actor's result for one weights version.
struct EvalReport {
  uint64_t run_id = 0, policy_version = 0;
  std::string split;
  metrics::MetricMeans means;
};

class LearnerChannel {
 public:
  virtual ~LearnerChannel() = default;

  // Takes what arrived: the newest run control, the newest weights (kept as
  // pending until taken), acks of this actor (applied to `outbox`, if given).
  virtual core::Status Poll(Outbox* outbox) = 0;
  virtual const std::optional<Control>& control() const = 0;
  virtual bool has_pending_weights() const = 0;
  // Weights taken are not pending again.
  virtual std::optional<Weights> TakePendingWeights() = 0;
  // When the channel checked `w` by importing it into a policy of the actor's
  // config and that policy still holds it: copies it into `dst` and returns true
  // (no second parse of the bytes). False: import w.state.
  virtual core::Result<bool> CopyCheckedWeights(const Weights& w, policy::ActingPolicy* dst) {
    (void)w, (void)dst;
    return false;
  }
  virtual const AckState& ack() const = 0;

  // Sends everything in `outbox` that is due again to the current learner.
  virtual core::Status Resend(Outbox& outbox, double resend_seconds) = 0;
  // Writes `e` as trajectory `seq` of run `run_id` (the sending thread's call).
  // Unavailable: the write timed out (the learner is behind).
  virtual core::Status WriteTrajectory(uint64_t run_id, uint64_t seq, const Outbox::Entry& e) const = 0;
  virtual core::Status PublishEval(const EvalReport& e) = 0;
  // Publishes `r`, with the outbox's size.
  virtual void Report(const ActorReport& r, const Outbox* outbox) = 0;

  // Blocks until something may have arrived, for up to `seconds`; returns the seconds waited.
  virtual double Wait(double seconds) = 0;
  virtual const std::string& run_name() const = 0;
};

}  // namespace law::actor
