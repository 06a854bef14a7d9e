// An ack from any bytes, as an actor takes it (Cyclone's deserialiser), then
// the contract (common/wire/contract.h CheckAck) for a starting actor and for
// one that has sent seqs below 64. What it accepts covers only seqs the actor
// sent (or, starting, within bounds), its `above` strictly increasing above
// the watermark, and the durable set it makes (store::DurableSeqs::From)
// holds exactly those seqs.
#include <cstdio>
#include <cstdlib>

#include "common/store/durable_seqs.h"
#include "common/wire/contract.h"
#include "tests/fuzz/cdr_sample.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "ack_fuzz: %s\n", what);
  std::abort();
}

const law::fuzz::CdrType& Type() {
  static const law_wire_Ack example{};
  static const law::fuzz::CdrType t(law_wire_Ack_desc, &example);
  return t;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace law;
  fuzz::QuietLogs();
  law_wire_Ack s;
  if (!Type().FromCdr(fuzz::AsView(data, size), &s)) return 0;
  for (uint64_t sent_below : {uint64_t{0}, uint64_t{64}}) {
    if (wire::CheckAck(s, {0x77, sent_below})) continue;
    if (s.run_id != 0x77) Fail("accepted another run's ack");
    const uint64_t hi = sent_below > 0 ? sent_below : s.watermark + wire::kMaxSeqAhead;
    if (sent_below == 0 && s.watermark >= wire::kMaxStartSeq) Fail("a starting actor told to start beyond bounds");
    if (s.watermark > hi) Fail("accepted a watermark beyond what was sent");
    uint64_t prev = s.watermark;
    for (uint32_t i = 0; i < s.above._length; ++i) {
      if (s.above._buffer[i] <= prev || s.above._buffer[i] >= hi) Fail("accepted a seq out of order or not sent");
      prev = s.above._buffer[i];
    }
    const auto d = store::DurableSeqs::From(s.watermark, s.above._buffer, s.above._length);
    if (d.watermark < s.watermark || d.above.size() > s.above._length) Fail("the durable set is not the ack's");
    for (uint32_t i = 0; i < s.above._length; ++i)
      if (!d.Has(s.above._buffer[i])) Fail("a durable seq of the ack was lost");
  }
  Type().Free(&s);
  return 0;
}
