// An actor's side of the wire: its DDS participant, readers of the learner's
// run control, weights and acks, writers of its trajectories, status and
// evaluation results (in its own partition, wire::ActorPartition), and the
// status it reports at 1 Hz (to DDS and to its metrics file). Both kinds of
// actor (collecting, evaluating) talk to the learner through it.
//
// Every sample read is checked first (common/wire/contract.h): a control sample of
// another wire version, or one that breaks the contract, is refused with one
// warning and ignored; weights whose CRC does not match are ignored.
//
// Thread safety: one actor thread, except WriteTrajectory (the sending
// thread's); the metrics file's thread reads the last status through its own lock.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <string>

#include "actor/learner_channel.h"
#include "actor/outbox.h"
#include "actor/service.h"
#include "common/core/log.h"
#include "common/core/rng.h"
#include "common/monitor/metrics_log.h"
#include "common/store/durable_seqs.h"
#include "common/wire/dds.h"
#include "common/wire/protocol.h"

namespace law::actor {

// The learner channel over DDS.
class LearnerLink : public LearnerChannel {
 public:
  static core::Result<std::unique_ptr<LearnerLink>> Open(const ActorOptions& options, bool eval_actor,
                                                         std::shared_ptr<spdlog::logger> log);

  // Takes what arrived: the newest run control, the newest weights (kept as
  // pending until taken), acks of this actor (applied to `outbox`, if given).
  core::Status Poll(Outbox* outbox) override;
  const std::optional<Control>& control() const override { return control_; }
  bool has_pending_weights() const override { return pending_.has_value(); }
  std::optional<Weights> TakePendingWeights() override;
  // Weights of this version are applied: the same version is not pending again.
  void AppliedVersion(uint64_t version) override { applied_ = version; }
  const AckState& ack() const override { return ack_; }

  // Sends everything in `outbox` that is due again to the current learner.
  core::Status Resend(Outbox& outbox, double resend_seconds) override;
  // Writes `e` as trajectory `seq` of run `run_id`. Thread-safe (it reads only
  // what is fixed at Open), for the sending thread.
  core::Status WriteTrajectory(uint64_t run_id, uint64_t seq, const Outbox::Entry& e) const override;
  bool LearnerMatched() const { return traj_out_->Matched() > 0; }
  core::Status PublishEval(const EvalReport& e) override;
  // Publishes `r` (with the outbox's size) on the status topic and as the
  // metrics file's next line.
  void Report(const ActorReport& r, const Outbox* outbox) override;

  // Blocks on the DDS waitset (new control, weights, acks) for up to `seconds`;
  // returns the seconds waited.
  double Wait(double seconds) override;
  const std::string& run_name() const override { return opt_.run_name; }

 private:
  LearnerLink(ActorOptions opt, bool eval_actor, std::shared_ptr<spdlog::logger> log)
      : opt_(std::move(opt)), eval_actor_(eval_actor), log_(std::move(log)), incarnation_(core::RandomId()) {}
  void Refuse(const char* what, const std::string& why);
  Outbox::SendFn Writer();  // writes an outbox entry as a trajectory sample

  ActorOptions opt_;
  const bool eval_actor_;
  std::shared_ptr<spdlog::logger> log_;
  const uint64_t incarnation_;

  std::unique_ptr<wire::Participant> pp_;
  std::optional<wire::Reader<law_wire_Control>> control_in_;
  std::optional<wire::Reader<law_wire_Weights>> weights_in_;
  std::optional<wire::Reader<law_wire_Ack>> ack_in_;
  std::optional<wire::Writer<law_wire_Trajectory>> traj_out_;
  std::optional<wire::Writer<law_wire_ActorStatus>> status_out_;
  std::optional<wire::Writer<law_wire_EvalResult>> eval_out_;
  std::optional<wire::WaitSet> ws_;

  std::optional<Control> control_;
  std::optional<Weights> pending_;
  std::optional<uint64_t> applied_;
  AckState ack_;
  std::set<std::string> refused_logged_;  // kinds of refused samples logged (bounded: a few kinds)

  // The newest status as JSON, for the metrics log's thread.
  std::mutex status_mu_;
  nlohmann::json status_json_ = nlohmann::json::object();
  std::unique_ptr<monitor::MetricsLog> metrics_;
};

}  // namespace law::actor
