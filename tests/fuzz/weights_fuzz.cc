// A weights sample from any bytes, as an actor takes it (Cyclone's
// deserialiser), then the contract (common/wire/contract.h CheckWeights).
// What it accepts is of the bound run, within the size bound, with a config
// of bounded valid UTF-8 and a state whose CRC-32 is the sample's.
#include <cstdio>
#include <cstdlib>

#include "common/core/fileio.h"
#include "common/core/text.h"
#include "common/wire/contract.h"
#include "tests/fuzz/cdr_sample.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "weights_fuzz: %s\n", what);
  std::abort();
}

const law::fuzz::CdrType& Type() {
  static char cfg[] = "{}";
  static const law_wire_Weights example = [] {
    law_wire_Weights w{};
    w.policy_config_json = cfg;
    return w;
  }();
  static const law::fuzz::CdrType t(law_wire_Weights_desc, &example);
  return t;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace law;
  fuzz::QuietLogs();
  law_wire_Weights s;
  if (!Type().FromCdr(fuzz::AsView(data, size), &s)) return 0;
  const wire::WeightsContext ctx{0x77, 4096};
  if (!wire::CheckWeights(s, ctx)) {
    const std::string_view state(reinterpret_cast<const char*>(s.state._buffer), s.state._length);
    const std::string_view cfg = s.policy_config_json ? s.policy_config_json : "";
    if (s.run_id != ctx.run_id) Fail("accepted another run's weights");
    if (state.size() > ctx.max_bytes) Fail("accepted weights above the size bound");
    if (core::Crc32(state) != s.state_crc) Fail("accepted weights whose CRC does not match");
    if (cfg.size() > wire::kMaxConfigJsonBytes || !core::IsValidUtf8(cfg)) Fail("accepted a config unbounded");
  }
  Type().Free(&s);
  return 0;
}
