// A learner status sample from any bytes, as `law top` takes it (Cyclone's
// deserialiser), then the contract (common/wire/contract.h CheckLearnerStatus):
// what is accepted has a phase with a name and finite numbers to print.
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include "common/wire/contract.h"
#include "common/wire/protocol.h"
#include "tests/fuzz/cdr_sample.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "learner_status_fuzz: %s\n", what);
  std::abort();
}

const law::fuzz::CdrType& Type() {
  static const law_wire_LearnerStatus example{};
  static const law::fuzz::CdrType t(law_wire_LearnerStatus_desc, &example);
  return t;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace law;
  fuzz::QuietLogs();
  law_wire_LearnerStatus s;
  if (!Type().FromCdr(fuzz::AsView(data, size), &s)) return 0;
  if (!wire::CheckLearnerStatus(s)) {
    if (!wire::FromWire<wire::LearnerPhase>(s.phase)) Fail("accepted a phase with no name");
    for (double v : {s.beta, s.ingest_trajectories_per_s, s.ingest_steps_per_s, s.ingest_mb_per_s,
                     s.train_samples_per_s, s.loss, s.lag_min, s.lag_mean, s.lag_max, s.rss_mb})
      if (!std::isfinite(v)) Fail("accepted a number that is not finite");
  }
  Type().Free(&s);
  return 0;
}
