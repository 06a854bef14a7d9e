// An actor status sample from any bytes, as the learner and `law top` take it
// (Cyclone's deserialiser), then the contract (common/wire/contract.h
// CheckActorStatus). Beyond "no crash, no leak, no UB": what the contract
// accepts, every consumer can use: the registry takes it, the state has a
// name, and the numbers the metrics line and `law top` print are finite.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "common/wire/contract.h"
#include "learner/actor_registry.h"
#include "tests/fuzz/cdr_sample.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "actor_status_fuzz: %s\n", what);
  std::abort();
}

const law::fuzz::CdrType& Type() {
  static const law_wire_ActorStatus example{};
  static const law::fuzz::CdrType t(law_wire_ActorStatus_desc, &example);
  return t;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace law;
  fuzz::QuietLogs();
  law_wire_ActorStatus s;
  if (!Type().FromCdr(fuzz::AsView(data, size), &s)) return 0;
  if (!wire::CheckActorStatus(s, 0) && !wire::CheckActorStatus(s, s.run_id)) {
    if (!wire::FromWire<wire::ActorState>(s.state)) Fail("accepted a state with no name");
    for (double v : {s.steps_per_s, double(s.share_render), double(s.share_label), double(s.share_inference),
                     double(s.share_waiting), s.rss_mb})
      if (!std::isfinite(v)) Fail("accepted a number that is not finite");
    static learner::ActorRegistry registry(std::make_shared<spdlog::logger>("fuzz"));  // no sink: quiet
    const auto now = core::SteadyClock::now();
    registry.OnStatus(s, now);
    registry.Sweep(now);
    (void)registry.Describe(s.actor_id);
  }
  Type().Free(&s);
  return 0;
}
