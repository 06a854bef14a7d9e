#include "learner/prefetch.h"

#include <algorithm>
#include <chrono>

#include "learner/batch.h"

namespace law::learner {

core::Result<std::optional<policy::EpisodeData>> LoadEpisode(const store::TrajectoryStore& store, size_t index,
                                                             const store::RecordContract& contract,
                                                             SkippedRecord* skipped) {
  auto skip = [&](std::string why) -> std::optional<policy::EpisodeData> {
    if (skipped) *skipped = {index, std::move(why)};
    return std::nullopt;
  };
  auto bytes = store.Read(index);
  if (!bytes.ok()) {
    // A frame whose CRC no longer verifies is damage in this record only; any
    // other failure is the disk's, and training cannot go on without it.
    if (bytes.status().code() == core::StatusCode::kCorruption) return skip(bytes.status().ToString());
    return bytes.status();
  }
  const std::string origin = fmt::format("{}: record {}", store.path(), index);
  auto rec = store::DecodeTrajectory(*bytes, origin);
  if (!rec.ok()) return skip(rec.status().ToString());
  if (auto refused = store::CheckRecord(store::Summarize(*rec), contract))
    return skip(fmt::format("{}: {} ({})", origin, refused->message, Name(refused->kind)));
  return std::optional<policy::EpisodeData>(ToEpisodeData(*rec));
}

BatchPrefetcher::BatchPrefetcher(const store::TrajectoryStore& store, std::vector<size_t> order, size_t batch_size,
                                 store::RecordContract contract, size_t depth, std::vector<uint8_t> held)
    : store_(store),
      order_(std::move(order)),
      batch_size_(std::max<size_t>(1, batch_size)),
      contract_(contract),
      depth_(std::max<size_t>(1, depth)),
      held_(std::move(held)),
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
      if (order_[k] < held_.size() && held_[order_[k]]) {
        batch.held.push_back(order_[k]);
        continue;
      }
      SkippedRecord skipped;
      // The thread's boundary: what decoding a record throws (no memory, say)
      // ends the stream as an error, never the process.
      auto load = [&]() -> core::Result<std::optional<policy::EpisodeData>> {
        try {
          return LoadEpisode(store_, order_[k], contract_, &skipped);
        } catch (const std::exception& e) {
          return core::Status::Internal("{}: record {}: {}", store_.path(), order_[k], e.what());
        }
      };
      auto episode = load();
      if (!episode.ok()) {
        failure = episode.status();
        break;
      }
      if (!episode->has_value()) {
        batch.skipped.push_back(std::move(skipped));
        continue;
      }
      batch.records.push_back(order_[k]);
      batch.episodes.push_back(std::move(**episode));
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
