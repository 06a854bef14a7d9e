// A small trajectory record that satisfies the record contract at 4x4 images
// (three steps ending in STOP), for the learner's tests.
#pragma once

#include <cstdint>

#include "common/store/trajectory.h"

namespace law::testing {

inline store::TrajectoryRecord ContractRecord(uint32_t actor, uint64_t seq, uint64_t run_id) {
  store::TrajectoryRecord t;
  t.episode_id = "ep1";
  t.scene_id = "house1";
  t.instruction_tokens = {5, 6, 7, 0, 0};
  t.depth_size = t.rgb_size = 4;
  t.actor_id = actor;
  t.run_id = run_id;
  t.seq = seq;
  t.policy_version = 1;
  t.beta = 0.5f;
  t.oracle = "law-pano";
  t.success = true;
  for (int s = 0; s < 3; ++s) {
    store::StepRecord r;
    r.depth.assign(16, 100);
    r.rgb.assign(48, 7);
    r.prev_action = s == 0 ? -1 : 1;
    r.oracle_action = r.taken_action = s == 2 ? 0 : 1;
    r.progress = 0.3f * static_cast<float>(s);
    t.steps.push_back(r);
  }
  return t;
}

}  // namespace law::testing
