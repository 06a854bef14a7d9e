// The trainer: `epochs` passes over the store's trajectories, in batches of
// whole episodes, each pass in an order derived from (seed, iteration, epoch).
// A BatchPrefetcher (prefetch.h) reads and decodes the next batches on its own
// thread while a batch trains, so memory does not grow with the store.
//
// What it cannot use it leaves out, counted, and never fails for: a record
// that does not decode or breaks the record contract (learner/ingest.h) is
// skipped (named in one warning per record); a step whose loss or gradient is
// not finite makes no update (the policy skips it). Only a read error of the
// store fails an iteration.
#pragma once

#include <cstdint>
#include <functional>
#include <set>
#include <vector>

#include "common/config/train_config.h"
#include "common/policy/policy.h"
#include "common/store/trajectory_store.h"
#include "learner/ingest.h"

namespace law::learner {

struct TrainReport {
  double loss = 0;  // mean over the batches that updated
  double accuracy = 0;
  // The same over the last epoch's updates only (where the iteration ends; with
  // many epochs the means above are dominated by the early ones).
  double last_epoch_loss = 0, last_epoch_accuracy = 0;
  int batches = 0;                // that updated the weights
  size_t records = 0;             // trained on (each `epochs` times)
  size_t excluded = 0;            // skipped by the caller's filter
  size_t skipped_records = 0;     // distinct records training could not use
  int skipped_updates = 0;        // batches whose loss or gradient was not finite
  double input_wait_seconds = 0;  // blocked waiting for the prefetcher (input-bound time)
  uint64_t samples = 0;           // steps trained on, over all epochs
  // Gradient L2 norms before clipping, over the batches that updated.
  double grad_norm_mean = 0, grad_norm_p99 = 0, grad_norm_max = 0;
  int clipped = 0;  // updates whose gradient was scaled down to dagger.grad_clip
};

// The record contract training applies (the config's collection and policy sizes).
RecordContract TrainingContract(const config::TrainConfig& config);

class Trainer {
 public:
  Trainer(policy::Policy& policy, const config::TrainConfig& config);
  // Trains on records [0, n), n = store.size() when called, for `config.epochs`
  // passes; records appended meanwhile wait for the next call. With `exclude`,
  // record i is skipped when i < exclude->size() and (*exclude)[i] != 0 (e.g.
  // trajectories too stale to train on); the shuffle is over the included
  // records. `epochs` < 0: config.epochs. Errors only for a store that cannot be read.
  core::Result<TrainReport> TrainIteration(const store::TrajectoryStore& store, int iteration,
                                           const std::vector<uint8_t>* exclude = nullptr, int epochs = -1);
  // Called after every step (a live view of training: the service's metrics).
  void OnStep(std::function<void(const policy::TrainStats&)> f) { on_step_ = std::move(f); }

 private:
  policy::Policy& policy_;
  config::TrainConfig cfg_;
  std::function<void(const policy::TrainStats&)> on_step_;
  std::set<size_t> warned_;  // records named in a warning already (once per trainer)
};

}  // namespace law::learner
