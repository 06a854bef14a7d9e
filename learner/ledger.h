// Which of this run's trajectories are durable, per actor: the learner's
// exactly-once ledger. An actor's seqs are its draws, numbered from 0; the
// store holds every seq below the actor's watermark and each seq in `above`
// (out-of-order arrivals). The ledger is rebuilt from the store's keys when the
// learner starts, so a resumed learner acks exactly what is durable.
//
// Thread safety: none; the learner's ingest state guards it.
#pragma once

#include <cstdint>
#include <map>
#include <set>
#include <vector>

#include "common/store/trajectory.h"

namespace law::learner {

// One actor's durable seqs.
struct ActorLedger {
  uint64_t watermark = 0;    // every seq below is durable
  std::set<uint64_t> above;  // durable seqs >= watermark (never the watermark itself)
  bool Has(uint64_t seq) const { return seq < watermark || above.count(seq) > 0; }
  void Add(uint64_t seq);
};

class Ledger {
 public:
  // The durable seqs of run `run_id` among `keys` (a store's keys, any order).
  static Ledger FromKeys(const std::vector<store::TrajectoryKey>& keys, uint64_t run_id);

  bool Has(uint32_t actor, uint64_t seq) const;
  void Add(uint32_t actor, uint64_t seq);
  // The actor's ledger (empty for an actor never seen: watermark 0).
  const ActorLedger& Of(uint32_t actor) const;
  // Every actor with at least one durable trajectory, ascending.
  std::vector<uint32_t> Actors() const;

 private:
  std::map<uint32_t, ActorLedger> actors_;
};

}  // namespace law::learner
