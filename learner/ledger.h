// Which of this run's trajectories are durable, per actor: the learner's
// exactly-once ledger, one store::DurableSeqs per actor. It is rebuilt from
// the store's keys when the learner starts, so a resumed learner acks exactly
// what is durable.
//
// Thread safety: none; the learner's ingest state guards it.
#pragma once

#include <cstdint>
#include <map>
#include <vector>

#include "common/store/durable_seqs.h"
#include "common/store/trajectory.h"

namespace law::learner {

class Ledger {
 public:
  // The durable seqs of run `run_id` among `keys` (a store's keys, any order).
  static Ledger FromKeys(const std::vector<store::TrajectoryKey>& keys, uint64_t run_id);

  bool Has(uint32_t actor, uint64_t seq) const;
  void Add(uint32_t actor, uint64_t seq);
  // The actor's ledger (empty for an actor never seen: watermark 0).
  const store::DurableSeqs& Of(uint32_t actor) const;
  // Every actor with at least one durable trajectory, ascending.
  std::vector<uint32_t> Actors() const;

 private:
  std::map<uint32_t, store::DurableSeqs> actors_;
};

}  // namespace law::learner
