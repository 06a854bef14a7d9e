#include "learner/trainer.h"

#include <algorithm>
#include <cmath>

#include "common/core/crash_point.h"
#include "common/core/log.h"
#include "common/core/progress.h"
#include "common/core/rng.h"
#include "learner/prefetch.h"

namespace law::learner {

store::RecordContract TrainingContract(const config::TrainConfig& c) {
  store::RecordContract r;
  r.max_steps = c.max_steps;
  r.vocab_size = c.policy.vocab_size;
  r.depth_size = c.policy.depth_size;
  r.rgb_size = c.policy.rgb_size;
  return r;
}

Trainer::Trainer(policy::Policy& policy, const config::TrainConfig& config) : policy_(policy), cfg_(config) {
  policy_.SetGradClip(cfg_.grad_clip);  // the learning rate is set per iteration (LearningRate)
  policy_.SetTrainKernels(cfg_.train_kernels == "eager" ? policy::TrainKernels::kEager : policy::TrainKernels::kFused);
}

double Trainer::LearningRate(int iteration) const { return cfg_.lr * std::pow(cfg_.lr_decay, std::max(0, iteration)); }

void Trainer::PrepareCache(const store::TrajectoryStore& store) {
  const bool stale = !cache_.empty() && (cache_store_ != store.path() || [&] {
    for (const auto& e : cache_)
      if (e) return !policy_.FeaturesCurrent(*e->features);  // all share one generation
    return false;
  }());
  if (stale || !policy_.EncodersFixed() || cfg_.feature_cache_mb == 0) {
    cache_.clear();
    cache_records_ = cache_bytes_ = 0;
  }
  cache_store_ = store.path();
  if (cache_.size() < store.size()) cache_.resize(store.size());
}

// Kept if it fits the budget: features and labels, the frames dropped.
void Trainer::Keep(size_t index, policy::EpisodeData&& e) {
  if (!e.features || index >= cache_.size() || cache_[index]) return;
  const size_t bytes = policy_.FeatureBytes(*e.features) +
                       sizeof(int) * (e.tokens.size() + e.prev_action.size() + e.oracle_action.size() +
                                      e.oracle_action_2.size() + e.progress.size()) +
                       sizeof(policy::EpisodeData);
  if (cache_bytes_ + bytes > CacheBudget()) return;
  std::vector<uint16_t>().swap(e.depth);
  std::vector<uint8_t>().swap(e.rgb);
  cache_[index] = std::make_shared<const policy::EpisodeData>(std::move(e));
  cache_bytes_ += bytes;
  ++cache_records_;
}

core::Result<TrainReport> Trainer::TrainIteration(const store::TrajectoryStore& store, int iteration,
                                                  const std::vector<uint8_t>* exclude, int epochs) {
  if (epochs < 0) epochs = cfg_.epochs;
  policy_.SetLearningRate(LearningRate(iteration));
  const policy::LossParams loss_params{cfg_.inflection_coef, cfg_.progress_alpha, cfg_.stop_weight};
  const size_t n = store.size();
  if (exclude && exclude->size() > n)
    return core::Status::InvalidArgument("{}: exclusion list of {} records for a store of {}", store.path(),
                                         exclude->size(), n);
  std::vector<size_t> included;
  for (size_t i = 0; i < n; ++i)
    if (!exclude || i >= exclude->size() || !(*exclude)[i]) included.push_back(i);
  const size_t m = included.size();
  const size_t bs = static_cast<size_t>(cfg_.batch_size);
  core::Progress progress(fmt::format("train it {}", iteration), (m + bs - 1) / bs * epochs, "batches");
  TrainReport rep;
  rep.lr = LearningRate(iteration);
  rep.records = m;
  rep.excluded = n - m;
  const store::RecordContract contract = TrainingContract(cfg_);
  std::set<size_t> skipped;
  std::vector<double> norms;
  double loss_sum = 0, acc_sum = 0, norm_sum = 0;
  PrepareCache(store);
  for (int epoch = 0; epoch < epochs; ++epoch) {
    double epoch_loss = 0, epoch_acc = 0;
    int epoch_batches = 0;
    core::Rng rng(
        core::DeriveSeed(cfg_.seed, "shuffle", {static_cast<uint64_t>(iteration), static_cast<uint64_t>(epoch)}));
    std::vector<size_t> order = included;
    for (size_t i = m; i > 1; --i) std::swap(order[i - 1], order[rng.UniformInt(0, static_cast<int64_t>(i) - 1)]);
    std::vector<uint8_t> held(n);
    for (size_t i = 0; i < n; ++i) held[i] = cache_[i] != nullptr;
    BatchPrefetcher loader(store, std::move(order), bs, contract, BatchPrefetcher::kDefaultDepth, std::move(held));
    for (;;) {
      LAW_ASSIGN_OR_RETURN(Batch batch, loader.Next());
      for (const auto& s : batch.skipped) {
        skipped.insert(s.index);
        if (warned_.insert(s.index).second)
          core::Logger("train")->warn("training leaves out record {}: {} (warned once per record)", s.index, s.why);
      }
      if (batch.episodes.empty() && batch.held.empty() && batch.skipped.empty()) break;
      if (batch.episodes.empty() && batch.held.empty()) {
        progress.Add();
        continue;
      }
      std::vector<const policy::EpisodeData*> ptrs;
      for (const auto& d : batch.episodes) ptrs.push_back(&d);
      // Records read now get their features here (what TrainStep would compute),
      // so that they can be kept after the step.
      const bool encode = policy_.EncodersFixed() && !ptrs.empty() && cache_bytes_ < CacheBudget();
      if (encode) {
        LAW_ASSIGN_OR_RETURN(auto features, policy_.EncodeFixed(ptrs));
        for (size_t k = 0; k < features.size(); ++k) batch.episodes[k].features = std::move(features[k]);
      }
      for (size_t i : batch.held) ptrs.push_back(cache_[i].get());
      rep.cache_hits += batch.held.size();
      LAW_ASSIGN_OR_RETURN(auto st, policy_.TrainStep(ptrs, loss_params));
      if (encode)
        for (size_t k = 0; k < batch.episodes.size(); ++k) Keep(batch.records[k], std::move(batch.episodes[k]));
      core::CrashPoint("trainer.step");
      if (st.skipped) {
        ++rep.skipped_updates;
      } else {
        loss_sum += st.loss;
        acc_sum += st.accuracy;
        epoch_loss += st.loss;
        epoch_acc += st.accuracy;
        ++epoch_batches;
        norm_sum += st.grad_norm;
        norms.push_back(st.grad_norm);
        rep.clipped += cfg_.grad_clip > 0 && st.grad_norm > cfg_.grad_clip;
        rep.samples += static_cast<uint64_t>(st.steps);
        ++rep.batches;
      }
      if (on_step_) on_step_(st);
      progress.Add();
    }
    rep.input_wait_seconds += loader.wait_seconds();
    rep.last_epoch_loss = epoch_batches ? epoch_loss / epoch_batches : 0;
    rep.last_epoch_accuracy = epoch_batches ? epoch_acc / epoch_batches : 0;
  }
  progress.Finish();
  if (rep.skipped_updates > 0)
    core::Logger("train")->warn("iteration {}: {} of {} updates skipped (loss or gradient not finite)", iteration,
                                rep.skipped_updates, rep.skipped_updates + rep.batches);
  rep.skipped_records = skipped.size();
  rep.cache_records = cache_records_;
  rep.cache_bytes = cache_bytes_;
  rep.loss = rep.batches ? loss_sum / rep.batches : 0;
  rep.accuracy = rep.batches ? acc_sum / rep.batches : 0;
  rep.grad_norm_mean = rep.batches ? norm_sum / rep.batches : 0;
  if (!norms.empty()) {
    std::sort(norms.begin(), norms.end());
    rep.grad_norm_p99 = norms[std::min(norms.size() - 1, norms.size() * 99 / 100)];
    rep.grad_norm_max = norms.back();
  }
  return rep;
}

}  // namespace law::learner
