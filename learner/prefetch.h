// The trainer's input pipeline: a background thread reads, decodes and converts
// the next batches of a training order while the consumer trains on the current
// one.
//
// Memory: at most `depth` finished batches wait in the queue, one more is being
// built and the consumer holds the one it took, so memory is bounded by
// (depth + 2) batches whatever the store's size.
//
// Records training cannot use (damaged in a way the store's CRC missed, written
// by another build, or outside the record contract of common/store/record_contract.h) are
// left out of their batch and listed in Batch::skipped; they never stop the
// stream. A record that cannot be read (an I/O error) ends it: the batches
// before it are delivered in order, then its Status (naming the store and the
// record), which every later Next() returns again; the thread stops there.
//
// Thread safety: one consumer thread calls Next(). The store must outlive the
// loader; it may be appended to meanwhile (TrajectoryStore's contract). The
// destructor stops the thread and joins it, also mid-stream (it waits for the
// batch being built, never for the consumer).
#pragma once

#include <condition_variable>
#include <cstddef>
#include <deque>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/core/status.h"
#include "common/policy/policy.h"
#include "common/store/record_contract.h"
#include "common/store/trajectory_store.h"

namespace law::learner {

struct SkippedRecord {
  size_t index;
  std::string why;
};

struct Batch {
  std::vector<size_t> records;                // store indices read, in training order
  std::vector<policy::EpisodeData> episodes;  // theirs
  std::vector<size_t> held;                   // this batch's records the consumer holds (not read), in training order
  std::vector<SkippedRecord> skipped;         // records of this batch's slots that training cannot use
};

// Reads, decodes (store::DecodeTrajectory), checks against `contract` and
// converts (ToEpisodeData) record `index`: the synchronous path the loader runs
// ahead of the consumer. A record it cannot use is a SkippedRecord in *skipped
// (and an empty result); a read error is the error.
core::Result<std::optional<policy::EpisodeData>> LoadEpisode(const store::TrajectoryStore& store, size_t index,
                                                             const store::RecordContract& contract,
                                                             SkippedRecord* skipped = nullptr);

class BatchPrefetcher {
 public:
  static constexpr size_t kDefaultDepth = 2;

  // Batches are `batch_size` consecutive entries of `order` (the last one may be
  // shorter). Record i with held[i] != 0 (i < held.size()) is not read: the
  // consumer has it already (the trainer's feature cache). Starts the thread.
  BatchPrefetcher(const store::TrajectoryStore& store, std::vector<size_t> order, size_t batch_size,
                  store::RecordContract contract, size_t depth = kDefaultDepth, std::vector<uint8_t> held = {});
  ~BatchPrefetcher();
  BatchPrefetcher(const BatchPrefetcher&) = delete;
  BatchPrefetcher& operator=(const BatchPrefetcher&) = delete;

  // The next batch in order, blocking until it is ready; an empty batch once the
  // order is exhausted; the error that stopped the stream from then on.
  core::Result<Batch> Next();
  // Time the consumer spent blocked in Next() waiting for a batch so far: near
  // zero when decoding keeps up with training (the consumer's thread only).
  double wait_seconds() const { return wait_seconds_; }

 private:
  void Run();

  // Constant after construction.
  const store::TrajectoryStore& store_;
  const std::vector<size_t> order_;
  const size_t batch_size_;
  const store::RecordContract contract_;
  const size_t depth_;
  const std::vector<uint8_t> held_;

  // State below is protected by mu_.
  std::mutex mu_;
  std::condition_variable ready_;  // a batch was queued or the thread finished
  std::condition_variable space_;  // the consumer took a batch or asked to stop
  std::deque<core::Result<Batch>> queue_;
  bool finished_ = false;                    // the thread queued its last entry
  bool stop_ = false;                        // the destructor asked the thread to stop
  core::Status error_ = core::Status::Ok();  // the error Next() returned, repeated after

  double wait_seconds_ = 0;  // the consumer's thread only

  std::thread thread_;  // last: starts after every member above is built
};

}  // namespace law::learner
