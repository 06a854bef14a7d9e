// The trainer: `epochs` passes over the store's trajectories, in batches of
// whole episodes, each pass in an order derived from (seed, iteration, epoch).
// A BatchPrefetcher (prefetch.h) reads and decodes the next batches on its own
// thread while a batch trains, so memory does not grow with the store.
#pragma once

#include <cstdint>
#include <functional>
#include <vector>

#include "common/policy/policy.h"
#include "common/store/trajectory_store.h"
#include "learner/train_config.h"

namespace law::learner {

struct TrainReport {
  double loss = 0;  // mean over the batches
  double accuracy = 0;
  int batches = 0;
  size_t records = 0;             // trained on (each `epochs` times)
  size_t excluded = 0;            // skipped by the caller's filter
  double input_wait_seconds = 0;  // blocked waiting for the prefetcher (input-bound time)
  uint64_t samples = 0;           // steps trained on, over all epochs
};

class Trainer {
 public:
  Trainer(policy::Policy& policy, const TrainConfig& config);
  // Trains on records [0, n), n = store.size() when called, for `config.epochs`
  // passes; records appended meanwhile wait for the next call. With `exclude`,
  // record i is skipped when i < exclude->size() and (*exclude)[i] != 0 (e.g.
  // trajectories too stale to train on); the shuffle is over the included
  // records. A record that fails to read or decode is an error naming it.
  core::Result<TrainReport> TrainIteration(const store::TrajectoryStore& store, int iteration,
                                           const std::vector<uint8_t>* exclude = nullptr);
  // Called after every step (a live view of training: the service's metrics).
  void OnStep(std::function<void(const policy::TrainStats&)> f) { on_step_ = std::move(f); }

 private:
  policy::Policy& policy_;
  TrainConfig cfg_;
  std::function<void(const policy::TrainStats&)> on_step_;
};

}  // namespace law::learner
