// A small generated dataset for tests that need real episodes in real houses:
// one-floor houses, no val_unseen houses, the R2R vocabulary; and a policy that
// fits it (header-only, for tests that link law_datagen).
#pragma once

#include <cstdint>
#include <string>

#include "common/datagen/generator.h"
#include "common/policy/policy.h"
#include "tests/testing/fixtures.h"

namespace law::testing {

inline datagen::DatasetOptions SmallDataset(const std::string& out_dir, int houses, int episodes_per_house,
                                            int val_episodes_per_house, uint64_t seed) {
  datagen::DatasetOptions d;
  d.out_dir = out_dir;
  d.houses = houses;
  d.val_unseen_houses = 0;
  d.episodes_per_house = episodes_per_house;
  d.val_episodes_per_house = val_episodes_per_house;
  d.seed = seed;
  d.two_floor_every = 0;
  d.vocab_path = R2RPath("val_seen/val_seen.json.gz");
  return d;
}

// A small policy at those datasets' sensor sizes (16x16 RGB-D) and vocabulary.
inline policy::PolicyConfig SmallDatasetPolicy() {
  policy::PolicyConfig c;
  c.hidden = 16;
  c.text_hidden = 8;
  c.depth_size = c.rgb_size = 16;
  c.depth_channels = c.rgb_channels = 4;
  c.spatial_embed = 2;
  c.depth_out = c.rgb_out = 4;
  return c;
}

}  // namespace law::testing
