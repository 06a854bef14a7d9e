#include "learner/prefetch.h"

#include <algorithm>
#include <chrono>

#include "learner/batch.h"

namespace law::learner {

core::Result<policy::EpisodeData> LoadEpisode(const store::TrajectoryStore& store, size_t index) {
  LAW_ASSIGN_OR_RETURN(std::string bytes, store.Read(index));
  LAW_ASSIGN_OR_RETURN(auto rec, store::DecodeTrajectory(bytes, fmt::format("{}: record {}", store.path(), index)));
  return ToEpisodeData(rec);
}

BatchPrefetcher::BatchPrefetcher(const store::TrajectoryStore& store, std::vector<size_t> order, size_t batch_size,
                                 size_t depth)
    : store_(store),
      order_(std::move(order)),
      batch_size_(std::max<size_t>(1, batch_size)),
      depth_(std::max<size_t>(1, depth)),
      thread_([this] { Run(); }) {}

BatchPrefetcher::~BatchPrefetcher() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    stop_ = true;
  }
  space_.notify_all();
  thread_.join();
}

core::Result<Batch> BatchPrefetcher::Next() {
  std::unique_lock<std::mutex> lock(mu_);
  if (!error_.ok()) return error_;
  if (queue_.empty() && !finished_) {
    const auto t0 = std::chrono::steady_clock::now();
    ready_.wait(lock, [&] { return !queue_.empty() || finished_; });
    wait_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  if (queue_.empty()) return Batch{};
  core::Result<Batch> next = std::move(queue_.front());
  queue_.pop_front();
  space_.notify_one();
  if (!next.ok()) error_ = next.status();
  return next;
}

void BatchPrefetcher::Run() {
  for (size_t b = 0; b < order_.size(); b += batch_size_) {
    // Built outside the lock: the consumer keeps taking queued batches meanwhile.
    Batch batch;
    core::Status failure;
    for (size_t k = b; k < std::min(order_.size(), b + batch_size_); ++k) {
      auto episode = LoadEpisode(store_, order_[k]);
      if (!episode.ok()) {
        failure = episode.status();
        break;
      }
      batch.records.push_back(order_[k]);
      batch.episodes.push_back(std::move(episode).value());
    }
    std::unique_lock<std::mutex> lock(mu_);
    space_.wait(lock, [&] { return stop_ || queue_.size() < depth_; });
    if (stop_) break;
    queue_.push_back(failure.ok() ? core::Result<Batch>(std::move(batch)) : core::Result<Batch>(failure));
    ready_.notify_one();
    if (!failure.ok()) break;
  }
  std::lock_guard<std::mutex> lock(mu_);
  finished_ = true;
  ready_.notify_one();
}

}  // namespace law::learner
