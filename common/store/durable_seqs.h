// Which of one actor's trajectories are durable in the learner's store. An
// actor's seqs are its draws, numbered from 0: every seq below `watermark` is
// held, and each seq in `above` (those that arrived out of order). The
// learner's ledger keeps one per actor, its acks carry one to the actor, and
// the actor's outbox and collector read the same type: one meaning, one type.
//
// Thread safety: none (a value type).
#pragma once

#include <cstddef>
#include <cstdint>
#include <set>

namespace law::store {

struct DurableSeqs {
  uint64_t watermark = 0;    // every seq below is durable
  std::set<uint64_t> above;  // durable seqs > watermark (Add keeps the watermark itself out)

  bool Has(uint64_t seq) const { return seq < watermark || above.count(seq) > 0; }
  // `seq` is durable now; the watermark moves over every seq that then follows it.
  void Add(uint64_t seq);
  // What an ack says (`n` seqs at `above`, any order, duplicates and seqs
  // below the watermark allowed), in the form Add keeps.
  static DurableSeqs From(uint64_t watermark, const uint64_t* above, size_t n);
  bool operator==(const DurableSeqs& o) const { return watermark == o.watermark && above == o.above; }
};

}  // namespace law::store
