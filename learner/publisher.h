// What the learner writes on the wire: acks (per actor, where it stands),
// the weights (each new version, transient-local for late joiners), the run
// control (collect / pause / stop for an iteration) and its 1 Hz status.
//
// Thread safety: the DDS writers are thread-safe; each call builds its own
// sample.
#pragma once

#include <cstdint>
#include <list>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "common/config/train_config.h"
#include "common/core/mutex.h"
#include "common/policy/policy.h"
#include "common/store/checkpoint.h"
#include "common/wire/dds.h"
#include "learner/ledger.h"
#include "learner/schedule.h"
#include "learner/status.h"

namespace law::learner {

class Publisher {
 public:
  static constexpr size_t kMaxAckWriters = 1024;
  static core::Result<std::unique_ptr<Publisher>> Create(wire::Participant& pp, uint64_t run_id, uint64_t incarnation,
                                                         const config::TrainConfig& config,
                                                         std::shared_ptr<spdlog::logger> log,
                                                         size_t max_ack_writers = kMaxAckWriters);
  // The actor's durable seqs (failures are logged: the next ack repeats them),
  // in the actor's own partition (wire::ActorPartition: with DDS Security only
  // that actor may read there), by a writer of that partition made at the
  // actor's first ack. At most `max_ack_writers` are kept: the least recently
  // acked actor's writer goes first (made again at its next ack).
  void Ack(uint32_t actor, const store::DurableSeqs& l);
  // The ack writers kept now (at most max_ack_writers).
  size_t AckWriters() LAW_EXCLUDES(ack_mu_) {
    core::MutexLock lock(ack_mu_);
    return acks_.size();
  }
  // `policy`'s weights as version state.policy_version. Retried (bounded)
  // while readers that are behind hold the write back.
  core::Status Weights(const policy::Policy& policy, const store::Checkpoint& state);
  core::Status Control(wire::Command phase, int iteration, uint64_t policy_version);
  void Status(const LearnerNumbers& n);

 private:
  Publisher(wire::Participant& pp, uint64_t run_id, uint64_t incarnation, const config::TrainConfig& config,
            std::shared_ptr<spdlog::logger> log, size_t max_ack_writers)
      : pp_(pp),
        max_ack_writers_(max_ack_writers),
        run_id_(run_id),
        incarnation_(incarnation),
        cfg_(config),
        schedule_(config),
        log_(std::move(log)) {}
  core::Result<wire::Writer<law_wire_Ack>> AckWriter(uint32_t actor) LAW_REQUIRES(ack_mu_);

  wire::Participant& pp_;
  const size_t max_ack_writers_;
  const uint64_t run_id_, incarnation_;
  const config::TrainConfig cfg_;
  const DaggerSchedule schedule_;
  std::shared_ptr<spdlog::logger> log_;
  core::Mutex ack_mu_;
  std::list<uint32_t> ack_order_ LAW_GUARDED_BY(ack_mu_);  // actors acked, the most recent first
  std::map<uint32_t, std::pair<wire::Writer<law_wire_Ack>, std::list<uint32_t>::iterator>> acks_
      LAW_GUARDED_BY(ack_mu_);
  std::optional<wire::Writer<law_wire_Weights>> weights_;
  std::optional<wire::Writer<law_wire_Control>> control_;
  std::optional<wire::Writer<law_wire_LearnerStatus>> status_;
  // The CRC of the weights of each version published (the newest 16): the
  // control announces the one the actors are to take.
  core::Mutex crc_mu_;
  std::map<uint64_t, uint32_t> published_crc_ LAW_GUARDED_BY(crc_mu_);
};

}  // namespace law::learner
