// The trainer: `epochs` passes over every trajectory in the store, in batches
// of whole episodes, each pass in an order derived from (seed, iteration,
// epoch). Records are read from disk batch by batch, so memory does not grow
// with the store.
#pragma once

#include "common/policy/policy.h"
#include "common/store/trajectory_store.h"
#include "learner/train_config.h"

namespace law::learner {

struct TrainReport {
  double loss = 0;  // mean over the batches
  double accuracy = 0;
  int batches = 0;
};

class Trainer {
 public:
  Trainer(policy::Policy& policy, const TrainConfig& config);
  // Trains on records [0, store.size()) for `config.epochs` passes.
  core::Result<TrainReport> TrainIteration(const store::TrajectoryStore& store, int iteration);

 private:
  policy::Policy& policy_;
  TrainConfig cfg_;
};

}  // namespace law::learner
