#include "learner/ledger.h"

namespace law::learner {

Ledger Ledger::FromKeys(const std::vector<store::TrajectoryKey>& keys, uint64_t run_id) {
  Ledger l;
  for (const auto& k : keys)
    if (k.run_id == run_id) l.Add(k.actor_id, k.seq);
  return l;
}

bool Ledger::Has(uint32_t actor, uint64_t seq) const {
  auto it = actors_.find(actor);
  return it != actors_.end() && it->second.Has(seq);
}

void Ledger::Add(uint32_t actor, uint64_t seq) { actors_[actor].Add(seq); }

const store::DurableSeqs& Ledger::Of(uint32_t actor) const {
  static const store::DurableSeqs kEmpty;
  auto it = actors_.find(actor);
  return it == actors_.end() ? kEmpty : it->second;
}

std::vector<uint32_t> Ledger::Actors() const {
  std::vector<uint32_t> out;
  for (const auto& [id, _] : actors_) out.push_back(id);
  return out;
}

}  // namespace law::learner
