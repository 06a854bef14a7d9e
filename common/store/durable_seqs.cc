#include "common/store/durable_seqs.h"

namespace law::store {

void DurableSeqs::Add(uint64_t seq) {
  if (Has(seq)) return;
  above.insert(seq);
  while (!above.empty() && *above.begin() == watermark) {
    above.erase(above.begin());
    ++watermark;
  }
}

DurableSeqs DurableSeqs::From(uint64_t watermark, const uint64_t* above, size_t n) {
  DurableSeqs d;
  d.watermark = watermark;
  for (size_t i = 0; i < n; ++i) d.Add(above[i]);
  return d;
}

}  // namespace law::store
