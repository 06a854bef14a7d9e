// Pretraining of the policy's visual encoders on the simulator's own labels, as
// VLN-CE's encoders come pretrained (ImageNet for RGB, PointGoal navigation for
// depth) and frozen: the two CNN encoders of a policy config (the
// architecture a Policy of that config has) learn to tell, for each cell of
// their 4x4 output grid, which categories (wall, floor, stairs, bed, sofa, ...)
// and which room types that cell of the view shows. Nothing of an episode, an
// instruction or an oracle is used, so every supervision the experiment
// compares starts from the same encoders. The result loads through
// PolicyConfig::encoders_path. Torch stays inside this module.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "common/core/status.h"
#include "common/policy/policy.h"

namespace law::policy {

// The frames to learn from and their targets: per frame, per cell of a 4x4
// grid over the image (row-major from the top-left), the fraction of the
// cell's pixels of each class (a distribution: each cell sums to 1).
struct EncoderFrames {
  int depth_size = 0, rgb_size = 0;
  int category_classes = 0, room_classes = 0;
  size_t frames = 0;
  std::vector<uint16_t> depth;  // frames x depth_size^2, depth in [0, 1] x 65535 (as the records store it)
  std::vector<uint8_t> rgb;     // frames x rgb_size^2 x 3
  std::vector<float> category;  // frames x 16 x category_classes
  std::vector<float> room;      // frames x 16 x room_classes
};

struct EncoderPretrainOptions {
  int epochs = 8;
  int batch = 64;
  double lr = 1e-3;
  uint64_t seed = 0;
  double holdout = 0.1;  // the last share of the frames, never trained on: the report's numbers
  bool progress = true;
};

struct EncoderPretrainReport {
  double train_loss = 0;  // the last epoch's mean
  double holdout_loss = 0;
  // Held-out cells whose most likely category (room type) is the true one,
  // depth and RGB encoder each.
  double depth_category_accuracy = 0, depth_room_accuracy = 0;
  double rgb_category_accuracy = 0, rgb_room_accuracy = 0;
  double seconds = 0;
};

// Trains the encoders of `config` on `data`; the bytes to write to the file
// encoders_path names (a "LAWE" frame: their architecture and parameters).
core::Result<std::string> PretrainEncoders(const PolicyConfig& config, const EncoderFrames& data,
                                           const EncoderPretrainOptions& options, EncoderPretrainReport* report);

}  // namespace law::policy
