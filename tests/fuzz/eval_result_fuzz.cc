// An evaluation result from any bytes, as the learner takes it (Cyclone's
// deserialiser), then the contract (common/wire/contract.h CheckEvalResult). What is
// accepted must become its RUN/eval.jsonl line (nlohmann::json throws on a
// string that is not UTF-8: that killed the learner once) and read back with
// the same split and metrics.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>

#include "common/wire/contract.h"
#include "learner/status.h"
#include "tests/fuzz/cdr_sample.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "eval_result_fuzz: %s\n", what);
  std::abort();
}

const law::fuzz::CdrType& Type() {
  static char split[] = "val_seen";
  static const law_wire_EvalResult example = [] {
    law_wire_EvalResult e{};
    e.split = split;
    return e;
  }();
  static const law::fuzz::CdrType t(law_wire_EvalResult_desc, &example);
  return t;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace law;
  fuzz::QuietLogs();
  law_wire_EvalResult r;
  if (!Type().FromCdr(fuzz::AsView(data, size), &r)) return 0;
  if (!wire::CheckEvalResult(r, r.run_id, r.policy_version)) {
    std::string line;
    try {
      line = learner::EvalLine(r, 1.0);
    } catch (const std::exception& e) {
      Fail("an accepted result does not make a JSON line");
    }
    const auto j = nlohmann::json::parse(line, nullptr, false);
    if (!j.is_object() || j["split"] != std::string(r.split ? r.split : "") || j["sr"] != r.sr)
      Fail("the JSON line does not read back");
  }
  Type().Free(&r);
  return 0;
}
