// A run control sample from any bytes, as an actor takes it (Cyclone's
// deserialiser), then the contract (common/wire/contract.h CheckControl) both
// unbound and bound to a run. Beyond "no crash, no leak, no UB": what the
// contract accepts, the actor can use: its phase has a name, beta is in
// [0, 1], the supervision is short valid UTF-8, the run id is the bound one.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "common/core/text.h"
#include "common/wire/contract.h"
#include "common/wire/protocol.h"
#include "tests/fuzz/cdr_sample.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "control_fuzz: %s\n", what);
  std::abort();
}

const law::fuzz::CdrType& Type() {
  static char sup[] = "law-pano";
  static const law_wire_Control example = [] {
    law_wire_Control c{};
    c.supervision = sup;
    return c;
  }();
  static const law::fuzz::CdrType t(law_wire_Control_desc, &example);
  return t;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace law;
  fuzz::QuietLogs();
  law_wire_Control s;
  if (!Type().FromCdr(fuzz::AsView(data, size), &s)) return 0;
  constexpr uint64_t kBound = 0x77;
  for (uint64_t run : {uint64_t{0}, kBound}) {
    if (wire::CheckControl(s, run)) continue;
    if (run != 0 && s.run_id != run) Fail("accepted another run's control");
    if (s.run_id == 0) Fail("accepted run id 0");
    if (!wire::FromWire<wire::Command>(s.phase)) Fail("accepted a phase with no name");
    if (!std::isfinite(s.beta) || s.beta < 0 || s.beta > 1) Fail("accepted a beta outside [0, 1]");
    const std::string_view sup = s.supervision ? s.supervision : "";
    if (sup.size() > store::kMaxNameBytes || !core::IsValidUtf8(sup)) Fail("accepted a supervision name unbounded");
  }
  Type().Free(&s);
  return 0;
}
