// A trajectory sample from any bytes, as the learner takes it: in place
// (wire::ParseTrajectoryCdr over the serialized sample), then the whole
// contract (common/wire/contract.h CheckTrajectorySample). Beyond "no crash, no
// leak, no UB": what the contract accepts, training can use: the record
// decodes in full, satisfies the trainer's record contract, and agrees with
// the sample's key.
#include <cstdio>
#include <cstdlib>

#include "common/wire/cdr.h"
#include "common/wire/contract.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "trajectory_sample_fuzz: %s\n", what);
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace law;
  fuzz::QuietLogs();
  auto v = wire::ParseTrajectoryCdr(fuzz::AsView(data, size));
  if (!v.ok()) return 0;
  // The seeds' contract (tests/fuzz/make_seeds.cc): run 7, episodes "100".."104"
  // in the seeds' scene, 4x4 sensors, vocabulary 200, max_steps 20.
  static const wire::EpisodeIndex episodes = [] {
    wire::EpisodeIndex e;
    for (int i = 100; i < 105; ++i) e[std::to_string(i)] = "procedural/house_0/house_0.glb";
    return e;
  }();
  wire::TrajectoryContext c;
  c.run_id = 7;
  c.learner_version = 3;
  c.watermark = 0;
  c.record = {20, 200, 4, 4};
  c.episodes = &episodes;
  c.split = "the seeds' split";
  const auto verdict = wire::CheckTrajectorySample(*v, v->actor_id, c);
  if (const auto* a = std::get_if<wire::Accepted>(&verdict)) {
    auto rec = store::DecodeTrajectory(v->record, "fuzz");
    if (!rec.ok()) Fail("accepted a record that does not decode");
    if (store::CheckRecord(store::Summarize(*rec), c.record)) Fail("accepted a record training cannot use");
    if (rec->steps.size() != a->steps || rec->actor_id != v->actor_id || rec->seq != v->seq)
      Fail("the accepted record disagrees with its sample");
  }
  return 0;
}
