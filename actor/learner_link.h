// An actor's side of the wire: its DDS participant, readers of the learner's
// run control, weights and acks, writers of its trajectories, status and
// evaluation results (in its own partition, wire::ActorPartition), and the
// status it reports at 1 Hz (to DDS and to its metrics file). Both kinds of
// actor (collecting, evaluating) talk to the learner through it.
//
// Every sample read is checked first (common/wire/contract.h), and a refused
// one is ignored, counted by kind (in the status and the metrics line) and
// logged once per kind:
//  - the run: the actor serves one run, the one it first took a control of
//    (kept in RUN/actors/<actor|eval>-<id>.run_id, so a restarted actor serves
//    it again). A control, weights or ack of another run is refused. A new
//    learner incarnation with the run's id is that run's learner resumed (the
//    run id is the learner's run directory's); in plain mode anyone who has
//    read this run's samples can write one, which --secure's permissions stop.
//  - control: the contract, a supervision that parses (law-N within bounds),
//    and from the learner incarnation it follows, never an earlier iteration,
//    phase or weights version than the last (a replay).
//  - weights: of at most twice the size of the actor's own policy's, their CRC;
//    taken only once the run's control announces that version and CRC (so a
//    replayed or forged version is refused when the learner announces the
//    real one, and never blocks it), then only if they are weights of the
//    actor's own policy config (the architecture) and every value is finite.
//  - acks: none covering a seq the actor has not sent (CheckAck); a refused
//    ack leaves the outbox as it was.
//
// Thread safety: one actor thread, except WriteTrajectory (the sending
// thread's); the metrics file's thread reads the last status through its own lock.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <memory>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <utility>

#include "actor/learner_channel.h"
#include "actor/outbox.h"
#include "actor/service.h"
#include "common/core/log.h"
#include "common/core/rng.h"
#include "common/monitor/metrics_log.h"
#include "common/policy/policy.h"
#include "common/store/durable_seqs.h"
#include "common/wire/contract.h"
#include "common/wire/dds.h"
#include "common/wire/protocol.h"

namespace law::actor {

// The learner channel over DDS.
class LearnerLink : public LearnerChannel {
 public:
  // `policy`: the actor's own policy config, which every weights taken must fit.
  static core::Result<std::unique_ptr<LearnerLink>> Open(const ActorOptions& options, bool eval_actor,
                                                         const policy::PolicyConfig& policy,
                                                         std::shared_ptr<spdlog::logger> log);

  // Takes what arrived: the newest run control, the newest weights (kept as
  // pending until taken), acks of this actor (applied to `outbox`, if given).
  core::Status Poll(Outbox* outbox) override;
  const std::optional<Control>& control() const override { return control_; }
  bool has_pending_weights() const override { return pending_.has_value(); }
  std::optional<Weights> TakePendingWeights() override;
  core::Result<bool> CopyCheckedWeights(const Weights& w, policy::ActingPolicy* dst) override;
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
  // Samples refused, by kind.
  const wire::RefusalLog& refusals() const { return refusals_; }

 private:
  using WeightsKey = std::pair<uint64_t, uint32_t>;  // version, CRC
  LearnerLink(ActorOptions opt, bool eval_actor, std::shared_ptr<spdlog::logger> log)
      : opt_(std::move(opt)),
        eval_actor_(eval_actor),
        log_(log),
        incarnation_(core::RandomId()),
        refusals_(std::move(log), 64, "the learner's topics") {}
  core::Status LoadBinding();  // the run this actor serves, if it has served one
  void OnControl(const law_wire_Control& s);
  void OnWeights(const law_wire_Weights& s);
  void OnAck(const law_wire_Ack& s, Outbox* outbox);
  void TakeAnnounced();  // the candidate weights the control announces, checked, become pending
  core::Status CheckOwnPolicy(const WeightsKey& key, const std::string& state);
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

  policy::PolicyConfig policy_;  // the actor's own, ForImport
  uint64_t max_weights_bytes_ = 0;
  std::unique_ptr<policy::Policy> scratch_;  // of policy_: weights are checked by importing them here
  std::optional<WeightsKey> scratch_holds_;  // the checked weights scratch_ holds (none: mid-import or refused)
  uint64_t run_id_ = 0;                      // the run served (0: none yet)
  std::string binding_file_;
  std::optional<Control> control_;
  std::map<WeightsKey, Weights> candidates_;  // weights not (yet) announced, at most kMaxCandidates
  std::optional<WeightsKey> taken_;           // the last announced weights decided on (pending or refused)
  std::optional<Weights> pending_;
  AckState ack_;
  // Every seq written is below written_below_ (the sending thread's); the
  // first ack said every seq this actor may be told of is below start_below_.
  mutable std::atomic<uint64_t> written_below_{0};
  uint64_t start_below_ = 0;
  wire::RefusalLog refusals_;

  // The newest status as JSON, for the metrics log's thread.
  std::mutex status_mu_;
  nlohmann::json status_json_ = nlohmann::json::object();
  std::unique_ptr<monitor::MetricsLog> metrics_;
};

}  // namespace law::actor
