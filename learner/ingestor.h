// The learner's append-then-ack step: a batch of trajectory samples (read in
// place from DDS) is checked against the wire contract (common/wire/contract.h), deduped
// against the ledger, and what is accepted is appended to the durable store
// with one fdatasync; only then is it in the ledger, and the senders are told
// (the caller publishes the acks Ingest returns). Nothing refused or failed is
// acked, so the actor keeps it and sends it again: a store that refuses
// appends (a full disk) stores and acks nothing until it takes writes again.
//
// Besides the ledger it keeps what the learner reports of ingest: each stored
// record's lag (the learner's version at arrival minus the record's) and
// outcome, the duplicates, the refusals by kind, and the interval counters.
//
// Thread safety: none; the learner's ingest lock guards it. No DDS: the
// samples and their writers' identities are given.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <vector>

#include "common/core/clock.h"
#include "common/store/checkpoint.h"
#include "common/store/trajectory_store.h"
#include "common/wire/contract.h"
#include "learner/ledger.h"
#include "learner/status.h"

namespace law::learner {

class Ingestor {
 public:
  // `store` holds the records whose `keys` are given (TrajectoryStore::Open's);
  // `state` says at which store sizes each weights version was published (the
  // lag of the records already there). `context` is the contract of a sample;
  // its learner_version and watermark are filled per sample.
  Ingestor(store::TrajectoryStore& store, const std::vector<store::TrajectoryKey>& keys, uint64_t run_id,
           const store::Checkpoint& state, wire::TrajectoryContext context, std::shared_ptr<spdlog::logger> log);

  // Checks, dedups and stores `batch` (writer_actor[i]: the actor id the
  // partition of sample i's writer names). `learner_version`: the newest
  // weights version published. Returns the actors to ack (those with a sample
  // stored, or a duplicate: it missed the ack).
  std::set<uint32_t> Ingest(const std::vector<wire::TrajectoryView>& batch,
                            const std::vector<std::optional<uint32_t>>& writer_actor, uint64_t learner_version);
  // A sample too broken to parse (`what`: which kind, for the log line).
  void RefuseUnparsed(const std::string& error, const char* what);
  // Counts and logs a refusal of another sample type (status, eval).
  void Refuse(std::optional<uint32_t> sender, const store::Refused& r, std::string_view what) {
    refusals_.Refuse(sender, r, what);
  }

  const Ledger& ledger() const { return ledger_; }
  // Per stored record: learner version at arrival - record version.
  const std::vector<int32_t>& lag() const { return lag_; }
  // Successful episodes among records [from, to).
  uint64_t Successes(size_t from, size_t to) const;
  uint64_t duplicates() const { return duplicates_; }
  const wire::RefusalLog& refusals() const { return refusals_; }
  const std::string& store_error() const { return store_error_; }
  uint64_t store_refused_batches() const { return store_refused_batches_; }
  // The counters since the last call (and resets them).
  IngestInterval TakeInterval();
  // Its numbers into the learner's: duplicates, refusals, the store's state and
  // the rates since the last Fill (which starts the next interval).
  void Fill(LearnerNumbers* n);

 private:
  store::TrajectoryStore& store_;
  wire::TrajectoryContext context_;
  std::shared_ptr<spdlog::logger> log_;
  Ledger ledger_;
  wire::RefusalLog refusals_;
  std::vector<int32_t> lag_;
  std::vector<uint8_t> success_;  // per record: its episode's outcome
  uint64_t duplicates_ = 0;
  IngestInterval interval_;
  core::SteadyClock::time_point interval_start_ = core::SteadyClock::now();
  // The store refusing appends (a full disk): nothing is acked meanwhile.
  std::string store_error_;
  core::SteadyClock::time_point store_error_since_, store_error_logged_;
  uint64_t store_refused_batches_ = 0;
};

}  // namespace law::learner
