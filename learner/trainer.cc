#include "learner/trainer.h"

#include <algorithm>

#include "common/core/crash_point.h"
#include "common/core/progress.h"
#include "common/core/rng.h"
#include "learner/batch.h"

namespace law::learner {

Trainer::Trainer(policy::Policy& policy, const TrainConfig& config) : policy_(policy), cfg_(config) {
  policy_.SetLearningRate(cfg_.lr);
}

core::Result<TrainReport> Trainer::TrainIteration(const store::TrajectoryStore& store, int iteration) {
  const policy::LossParams loss_params{cfg_.inflection_coef, cfg_.progress_alpha};
  const size_t n = store.size();
  const size_t bs = static_cast<size_t>(cfg_.batch_size);
  core::Progress progress(fmt::format("train it {}", iteration), (n + bs - 1) / bs * cfg_.epochs, "batches");
  TrainReport rep;
  double loss_sum = 0, acc_sum = 0;
  for (int epoch = 0; epoch < cfg_.epochs; ++epoch) {
    core::Rng rng(
        core::DeriveSeed(cfg_.seed, "shuffle", {static_cast<uint64_t>(iteration), static_cast<uint64_t>(epoch)}));
    std::vector<size_t> order(n);
    for (size_t i = 0; i < n; ++i) order[i] = i;
    for (size_t i = n; i > 1; --i) std::swap(order[i - 1], order[rng.UniformInt(0, static_cast<int64_t>(i) - 1)]);
    for (size_t b = 0; b < n; b += bs) {
      std::vector<policy::EpisodeData> data;
      for (size_t k = b; k < std::min(n, b + bs); ++k) {
        LAW_ASSIGN_OR_RETURN(std::string bytes, store.Read(order[k]));
        LAW_ASSIGN_OR_RETURN(auto rec,
                             store::DecodeTrajectory(bytes, fmt::format("{}: record {}", store.path(), order[k])));
        data.push_back(ToEpisodeData(rec));
      }
      std::vector<const policy::EpisodeData*> ptrs;
      for (const auto& d : data) ptrs.push_back(&d);
      LAW_ASSIGN_OR_RETURN(auto st, policy_.TrainStep(ptrs, loss_params));
      core::CrashPoint("trainer.step");
      loss_sum += st.loss;
      acc_sum += st.accuracy;
      ++rep.batches;
      progress.Add();
    }
  }
  progress.Finish();
  rep.loss = rep.batches ? loss_sum / rep.batches : 0;
  rep.accuracy = rep.batches ? acc_sum / rep.batches : 0;
  return rep;
}

}  // namespace law::learner
