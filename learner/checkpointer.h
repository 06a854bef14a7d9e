// Checkpoints of a run (RUN/checkpoints/ckpt-NNNNNN.law): each written
// atomically, the newest `keep` kept; on resume the newest that verifies is
// used and every damaged one passed over is logged once.
#pragma once

#include <string>
#include <vector>

#include "common/store/checkpoint.h"

namespace law::learner {

class Checkpointer {
 public:
  Checkpointer(std::string dir, int keep) : dir_(std::move(dir)), keep_(keep) {}
  core::Status Save(const store::Checkpoint& c);
  // NotFound when the directory holds no valid checkpoint.
  core::Result<store::Checkpoint> LoadLatest();
  // Damaged checkpoints the last LoadLatest passed over (their errors).
  const std::vector<std::string>& skipped() const { return skipped_; }
  const std::string& dir() const { return dir_; }

 private:
  std::string dir_;
  int keep_;
  std::vector<std::string> skipped_;
};

}  // namespace law::learner
