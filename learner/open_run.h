// Where a run stands when a process that trains starts (law-learner, `law
// train`): its directory, the store (with every record's key), the policy at
// the config's size on `device`, the checkpointer, and the state to go on from
// (fresh, or the newest valid checkpoint with its weights and optimizer loaded
// when resuming). The train log is completed from that checkpoint if a kill
// left it a line short, and the config snapshot is written.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "common/config/train_config.h"
#include "common/policy/policy.h"
#include "common/store/checkpoint.h"
#include "common/store/trajectory_store.h"
#include "learner/checkpointer.h"
#include "learner/run_dir.h"

namespace law::learner {

struct OpenedRun {
  std::unique_ptr<RunDir> dir;
  std::unique_ptr<store::TrajectoryStore> store;
  std::vector<store::TrajectoryKey> keys;  // of every stored record, in store order
  std::unique_ptr<policy::Policy> policy;
  std::unique_ptr<Checkpointer> checkpointer;
  store::Checkpoint state;
};

core::Result<OpenedRun> OpenRun(const config::TrainConfig& config, const std::string& run_dir, bool resume,
                                bool direct_io, const std::string& device = "cpu");

}  // namespace law::learner
