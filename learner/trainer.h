// The trainer: `epochs` passes over the store's trajectories, in batches of
// whole episodes, each pass in an order derived from (seed, iteration, epoch).
// A BatchPrefetcher (prefetch.h) reads and decodes the next batches on its own
// thread while a batch trains, so memory does not grow with the store (beyond
// the feature cache's budget, below).
//
// Feature cache: when the policy's visual encoders are fixed (EncodersFixed:
// freeze_encoders), a record's frame features are computed once, when it is
// first trained on, and the record is kept as features plus its labels (its
// frames dropped), up to dagger.feature_cache_mb; later passes take it from
// there, neither reading the store nor running the encoders. Records beyond the
// budget are read and encoded every pass, as without the cache. Training is the
// same either way up to float rounding (a batch's episodes are ordered read
// first, then cached). The cache lives as long as the trainer, for one store
// and one set of encoder weights (dropped when either changes).
//
// What it cannot use it leaves out, counted, and never fails for: a record
// that does not decode or breaks the record contract (common/store/record_contract.h) is
// skipped (named in one warning per record); a step whose loss or gradient is
// not finite makes no update (the policy skips it). Only a read error of the
// store fails an iteration.
#pragma once

#include <cstdint>
#include <functional>
#include <memory>
#include <set>
#include <string>
#include <vector>

#include "common/config/train_config.h"
#include "common/policy/policy.h"
#include "common/store/record_contract.h"
#include "common/store/trajectory_store.h"

namespace law::learner {

struct TrainReport {
  double lr = 0;    // the learning rate it trained at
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
  // The feature cache: episodes trained from it (over all epochs), and what it
  // holds at the end of the iteration.
  uint64_t cache_hits = 0;
  size_t cache_records = 0, cache_bytes = 0;
};

// The record contract training applies (the config's collection and policy sizes).
store::RecordContract TrainingContract(const config::TrainConfig& config);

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
  // What iteration `iteration` trains at: dagger.lr * dagger.lr_decay^iteration.
  double LearningRate(int iteration) const;
  // Called after every step (a live view of training: the service's metrics).
  void OnStep(std::function<void(const policy::TrainStats&)> f) { on_step_ = std::move(f); }

 private:
  policy::Policy& policy_;
  config::TrainConfig cfg_;
  std::function<void(const policy::TrainStats&)> on_step_;
  std::set<size_t> warned_;  // records named in a warning already (once per trainer)

  // The feature cache (see above): by record index, null when not cached.
  void PrepareCache(const store::TrajectoryStore& store);
  void Keep(size_t index, policy::EpisodeData&& episode);
  size_t CacheBudget() const { return static_cast<size_t>(cfg_.feature_cache_mb * 1048576.0); }
  std::string cache_store_;
  std::vector<std::shared_ptr<const policy::EpisodeData>> cache_;
  size_t cache_records_ = 0, cache_bytes_ = 0;
};

}  // namespace law::learner
