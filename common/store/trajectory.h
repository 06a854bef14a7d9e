// A collected trajectory (the record schema of idl/law_records.proto as a plain
// struct) and its encoding: the bytes an actor sends are the bytes the learner stores.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/status.h"
#include "common/geometry/geometry.h"
#include "common/policy/policy.h"

namespace law::store {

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

std::string EncodeTrajectory(const TrajectoryRecord& t);
// Validates sizes and ranges; errors name the field and value.
core::Result<TrajectoryRecord> DecodeTrajectory(const std::string& bytes, const std::string& origin);
// Training view of a record.
policy::EpisodeData ToEpisodeData(const TrajectoryRecord& t);

uint16_t QuantizeDepth(float d);  // [0,1] -> [0, 65535]

}  // namespace law::store
