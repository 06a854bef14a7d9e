// A collected trajectory (the record schema of idl/law_records.proto as a plain
// struct) and its encoding: the bytes an actor sends are the bytes the learner stores.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/status.h"
#include "common/geometry/geometry.h"

namespace law::store {

// The record schema this build writes and reads (Trajectory.schema_version).
inline constexpr uint32_t kTrajectorySchemaVersion = 1;

struct StepRecord {
  std::vector<uint16_t> depth;  // depth_size^2, depth in [0,1] * 65535
  std::vector<uint8_t> rgb;     // rgb_size^2 * 3
  int prev_action = -1;
  int oracle_action = 0;
  int taken_action = 0;
  int oracle_action_2 = -1;
  geometry::Pose pose;
  float progress = 0;
};

struct TrajectoryRecord {
  std::string episode_id;
  std::string scene_id;
  std::vector<int> instruction_tokens;
  int depth_size = 0;
  int rgb_size = 0;
  std::vector<StepRecord> steps;
  bool stopped = false;
  bool success = false;
  float distance_to_goal = 0;
  uint64_t policy_version = 0;
  float beta = 1;
  uint32_t actor_id = 0;
  uint64_t run_id = 0;
  uint64_t seq = 0;
  std::string oracle;
  int dagger_iteration = 0;
};

// What identifies a record and places it in the run, read without decoding
// the steps: (actor_id, run_id, seq) is the dedup key.
struct TrajectoryKey {
  std::string episode_id;
  bool success = false;  // the episode's outcome (Outcome.success)
  uint32_t actor_id = 0;
  uint64_t run_id = 0;
  uint64_t seq = 0;
  int dagger_iteration = 0;
  uint64_t policy_version = 0;
  bool operator<(const TrajectoryKey& o) const;  // by (actor_id, run_id, seq)
};

// What a decoder found wrong with a record (for callers that count faults by
// kind; the Status says it in words).
enum class RecordFault {
  kNone,
  kNotARecord,  // not a protobuf message of this schema, or a step that is not one
  kSchema,      // another schema version
  kImage,       // image sizes out of range, or image bytes that do not match them
  kAction,      // an action outside STOP..TURN_RIGHT (-1 where "none" is allowed)
  kNumber,      // a pose or progress value that is not finite
};

std::string EncodeTrajectory(const TrajectoryRecord& t);
// Validates the schema version, sizes, ranges and finite numbers; errors name
// the field and value. With `fault`, also says which kind of check failed.
core::Result<TrajectoryRecord> DecodeTrajectory(std::string_view bytes, const std::string& origin,
                                                RecordFault* fault = nullptr);
// The same checks without copying the images (the learner's ingest): the
// record's fields with `steps` left empty, how many steps it has, and the
// range of its progress targets.
struct TrajectorySummary {
  TrajectoryRecord header;
  size_t steps = 0;
  float progress_min = 0, progress_max = 0;  // 0, 0 without steps
};
core::Result<TrajectorySummary> ValidateTrajectory(std::string_view bytes, const std::string& origin,
                                                   RecordFault* fault = nullptr);
// The summary of a decoded record (what ValidateTrajectory would return for its bytes).
TrajectorySummary Summarize(const TrajectoryRecord& t);
// The key fields only (skips the steps without copying them).
core::Result<TrajectoryKey> DecodeTrajectoryKey(std::string_view bytes, const std::string& origin);

// [0,1] -> [0, 65535], to the nearest (std::lround's value on [0, 1]); below 0 and
// NaN -> 0, above 1 -> 65535. Inline and branch-free so a row of pixels vectorises
// (the actor quantises every depth pixel it records).
inline uint16_t QuantizeDepth(float d) {
  const float c = d > 0.0f ? (d < 1.0f ? d : 1.0f) : 0.0f;
  return static_cast<uint16_t>(c * 65535.0f + 0.5f);
}

}  // namespace law::store
