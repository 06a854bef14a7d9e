#include "learner/trainer.h"

#include <algorithm>

#include "common/core/crash_point.h"
#include "common/core/progress.h"
#include "common/core/rng.h"
#include "learner/prefetch.h"

namespace law::learner {

Trainer::Trainer(policy::Policy& policy, const TrainConfig& config) : policy_(policy), cfg_(config) {
  policy_.SetLearningRate(cfg_.lr);
}

core::Result<TrainReport> Trainer::TrainIteration(const store::TrajectoryStore& store, int iteration,
                                                  const std::vector<uint8_t>* exclude) {
  const policy::LossParams loss_params{cfg_.inflection_coef, cfg_.progress_alpha};
  const size_t n = store.size();
  if (exclude && exclude->size() > n)
    return core::Status::InvalidArgument("{}: exclusion list of {} records for a store of {}", store.path(),
                                         exclude->size(), n);
  std::vector<size_t> included;
  for (size_t i = 0; i < n; ++i)
    if (!exclude || i >= exclude->size() || !(*exclude)[i]) included.push_back(i);
  const size_t m = included.size();
  const size_t bs = static_cast<size_t>(cfg_.batch_size);
  core::Progress progress(fmt::format("train it {}", iteration), (m + bs - 1) / bs * cfg_.epochs, "batches");
  TrainReport rep;
  rep.records = m;
  rep.excluded = n - m;
  double loss_sum = 0, acc_sum = 0;
  for (int epoch = 0; epoch < cfg_.epochs; ++epoch) {
    core::Rng rng(
        core::DeriveSeed(cfg_.seed, "shuffle", {static_cast<uint64_t>(iteration), static_cast<uint64_t>(epoch)}));
    std::vector<size_t> order = included;
    for (size_t i = m; i > 1; --i) std::swap(order[i - 1], order[rng.UniformInt(0, static_cast<int64_t>(i) - 1)]);
    BatchPrefetcher loader(store, std::move(order), bs);
    for (;;) {
      LAW_ASSIGN_OR_RETURN(Batch batch, loader.Next());
      if (batch.episodes.empty()) break;
      std::vector<const policy::EpisodeData*> ptrs;
      for (const auto& d : batch.episodes) ptrs.push_back(&d);
      LAW_ASSIGN_OR_RETURN(auto st, policy_.TrainStep(ptrs, loss_params));
      core::CrashPoint("trainer.step");
      loss_sum += st.loss;
      acc_sum += st.accuracy;
      rep.samples += static_cast<uint64_t>(st.steps);
      ++rep.batches;
      if (on_step_) on_step_(st);
      progress.Add();
    }
    rep.input_wait_seconds += loader.wait_seconds();
  }
  progress.Finish();
  rep.loss = rep.batches ? loss_sum / rep.batches : 0;
  rep.accuracy = rep.batches ? acc_sum / rep.batches : 0;
  return rep;
}

}  // namespace law::learner
