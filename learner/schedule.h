// The DAgger schedule (VLN-CE): iteration i collects update_size new episodes
// with beta = p^i (iteration 0 is teacher forcing) under the supervision of
// that iteration ("a->b" switches at switch_iteration), then trains. The
// learner process drives it on its own; `law train` drives it in one process.
#pragma once

#include <string>

#include "common/config/train_config.h"

namespace law::learner {

class DaggerSchedule {
 public:
  explicit DaggerSchedule(const config::TrainConfig& config) : c_(config) {}

  int iterations() const { return c_.iterations; }
  int update_size() const { return c_.update_size; }
  double Beta(int iteration) const;
  std::string Supervision(int iteration) const;
  // An iteration's collection is complete once this many of its episodes are durable.
  bool CollectionComplete(int stored) const { return stored >= c_.update_size; }
  // Every iteration trained (`completed` = iterations checkpointed).
  bool Finished(int completed) const { return completed >= c_.iterations; }

 private:
  config::TrainConfig c_;
};

}  // namespace law::learner
