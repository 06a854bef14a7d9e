// The DAgger schedule (VLN-CE): iteration i collects update_size new episodes
// with beta = p^i under the supervision of that iteration ("a->b" switches at
// switch_iteration), then trains `epochs` passes over everything collected.
// Iteration 0 (beta 1) is teacher forcing, and may be a phase of its own size
// (tf_episodes, tf_epochs). The DaggerDriver runs it, in law-learner and in
// `law train`.
#pragma once

#include <string>

#include "common/config/train_config.h"

namespace law::learner {

class DaggerSchedule {
 public:
  explicit DaggerSchedule(const config::TrainConfig& config) : c_(config) {}

  int iterations() const { return c_.iterations; }
  double Beta(int iteration) const;
  std::string Supervision(int iteration) const;
  // New episodes iteration `it` collects, and the epochs it trains.
  int UpdateSize(int it) const { return it == 0 && c_.tf_episodes > 0 ? c_.tf_episodes : c_.update_size; }
  int Epochs(int it) const { return it == 0 && c_.tf_epochs >= 0 ? c_.tf_epochs : c_.epochs; }
  // The draws before iteration `it` (where its draws start, in one actor's sequence).
  uint64_t FirstDraw(int it) const;
  // Iteration `it`'s collection is complete once this many of its episodes are durable.
  bool CollectionComplete(int it, int stored) const { return stored >= UpdateSize(it); }
  // The one pause rule, `stored` being the records durable since the last
  // training snapshot. Sync (service.mode, the paper's regime): the actors
  // pause once iteration `it`'s episodes are in, and its training waits for
  // them to drain. Async: they collect on while `it` trains, and pause once the
  // next iteration's episodes are in, until the new weights.
  bool Pause(int it, bool training, int stored) const {
    return c_.mode == config::ServiceMode::kSync ? !training && CollectionComplete(it, stored)
                                                 : training && CollectionComplete(it + 1, stored);
  }
  // Every iteration trained (`completed` = iterations checkpointed).
  bool Finished(int completed) const { return completed >= c_.iterations; }

 private:
  config::TrainConfig c_;
};

}  // namespace law::learner
