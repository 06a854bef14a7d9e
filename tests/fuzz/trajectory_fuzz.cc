// The trajectory record decoders (common/store/trajectory.h) on arbitrary bytes: the
// learner runs ValidateTrajectory on every sample off the wire, DecodeTrajectory on
// every stored record it trains on, and DecodeTrajectoryKey on every record when it
// opens the store. Beyond "no crash, no leak, no UB", the three must agree: a record
// the ingest accepts must decode, and its key must decode (or the learner could store
// a record that stops its own restart), and what decodes must re-encode to a record
// that decodes to the same thing.
#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "common/store/trajectory.h"
#include "tests/fuzz/fuzz_input.h"

namespace {

using law::store::TrajectoryRecord;

[[noreturn]] void Fail(const char* what) {
  std::fprintf(stderr, "trajectory_fuzz: %s\n", what);
  std::abort();
}

bool SameBits(float a, float b) { return std::memcmp(&a, &b, sizeof(a)) == 0; }

bool SameHeader(const TrajectoryRecord& a, const TrajectoryRecord& b) {
  return a.episode_id == b.episode_id && a.scene_id == b.scene_id && a.instruction_tokens == b.instruction_tokens &&
         a.depth_size == b.depth_size && a.rgb_size == b.rgb_size && a.stopped == b.stopped && a.success == b.success &&
         SameBits(a.distance_to_goal, b.distance_to_goal) && a.policy_version == b.policy_version &&
         SameBits(a.beta, b.beta) && a.actor_id == b.actor_id && a.run_id == b.run_id && a.seq == b.seq &&
         a.oracle == b.oracle && a.dagger_iteration == b.dagger_iteration;
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  law::fuzz::QuietLogs();
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string_view bytes = law::fuzz::AsView(data, size);
  auto full = law::store::DecodeTrajectory(bytes, "fuzz");
  auto summary = law::store::ValidateTrajectory(bytes, "fuzz");
  auto key = law::store::DecodeTrajectoryKey(bytes, "fuzz");
  if (full.ok() != summary.ok()) Fail("DecodeTrajectory and ValidateTrajectory disagree");
  if (!full.ok()) return 0;
  if (summary->steps != full->steps.size() || !summary->header.steps.empty() || !SameHeader(*full, summary->header))
    Fail("ValidateTrajectory's summary differs from DecodeTrajectory's record");
  if (!key.ok()) Fail("a record that decodes has a key that does not");
  if (key->episode_id != full->episode_id || key->actor_id != full->actor_id || key->run_id != full->run_id ||
      key->seq != full->seq || key->dagger_iteration != full->dagger_iteration ||
      key->policy_version != full->policy_version)
    Fail("DecodeTrajectoryKey's key differs from DecodeTrajectory's record");

  const std::string encoded = law::store::EncodeTrajectory(*full);
  auto again = law::store::DecodeTrajectory(encoded, "fuzz re-encoded");
  if (!again.ok()) Fail("a decoded record, encoded again, does not decode");
  if (!SameHeader(*full, *again) || again->steps.size() != full->steps.size())
    Fail("a decoded record, encoded again, decodes to another record");
  for (size_t i = 0; i < full->steps.size(); ++i) {
    const auto &a = full->steps[i], &b = again->steps[i];
    if (a.depth != b.depth || a.rgb != b.rgb || a.prev_action != b.prev_action || a.oracle_action != b.oracle_action ||
        a.taken_action != b.taken_action || a.oracle_action_2 != b.oracle_action_2 ||
        a.pose.position != b.pose.position || a.pose.rotation.coeffs() != b.pose.rotation.coeffs() ||
        !SameBits(a.progress, b.progress))
      Fail("a decoded step, encoded again, decodes to another step");
  }
  return 0;
}
