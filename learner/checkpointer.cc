#include "learner/checkpointer.h"

#include "common/core/log.h"

namespace law::learner {

core::Status Checkpointer::Save(const store::Checkpoint& c) { return store::SaveCheckpoint(dir_, c, keep_); }

core::Result<store::Checkpoint> Checkpointer::LoadLatest() {
  skipped_.clear();
  auto c = store::LoadLatestCheckpoint(dir_, &skipped_);
  for (const auto& s : skipped_) core::Logger("learner")->warn("skipping damaged checkpoint: {}", s);
  return c;
}

}  // namespace law::learner
