// What the learner writes on the wire: acks (per actor, where it stands),
// the weights (each new version, transient-local for late joiners), the run
// control (collect / pause / stop for an iteration) and its 1 Hz status.
//
// Thread safety: the DDS writers are thread-safe; each call builds its own
// sample.
#pragma once

#include <cstdint>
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
  static core::Result<std::unique_ptr<Publisher>> Create(wire::Participant& pp, uint64_t run_id, uint64_t incarnation,
                                                         const config::TrainConfig& config,
                                                         std::shared_ptr<spdlog::logger> log);
  // The actor's durable seqs (failures are logged: the next ack repeats them).
  void Ack(uint32_t actor, const store::DurableSeqs& l);
  // `policy`'s weights as version state.policy_version. Retried (bounded)
  // while readers that are behind hold the write back.
  core::Status Weights(const policy::Policy& policy, const store::Checkpoint& state);
  core::Status Control(wire::Command phase, int iteration, uint64_t policy_version);
  void Status(const LearnerNumbers& n);

 private:
  Publisher(uint64_t run_id, uint64_t incarnation, const config::TrainConfig& config,
            std::shared_ptr<spdlog::logger> log)
      : run_id_(run_id), incarnation_(incarnation), cfg_(config), schedule_(config), log_(std::move(log)) {}

  const uint64_t run_id_, incarnation_;
  const config::TrainConfig cfg_;
  const DaggerSchedule schedule_;
  std::shared_ptr<spdlog::logger> log_;
  std::optional<wire::Writer<law_wire_Ack>> ack_;
  std::optional<wire::Writer<law_wire_Weights>> weights_;
  std::optional<wire::Writer<law_wire_Control>> control_;
  std::optional<wire::Writer<law_wire_LearnerStatus>> status_;
  // The CRC of the weights of each version published (the newest 16): the
  // control announces the one the actors are to take.
  core::Mutex crc_mu_;
  std::map<uint64_t, uint32_t> published_crc_ LAW_GUARDED_BY(crc_mu_);
};

}  // namespace law::learner
