// The learner's durable trajectory store: an append-only log of records, each a
// core framing frame (magic "LAWT", version 1, length, CRCs, payload). Opening
// scans and verifies every record (and can hand back every record's key on the
// way); a torn tail (a crash mid-append) is cut off and reported, never read.
// Dedup by (actor, run, seq) is the caller's (it knows the keys).
//
// Thread safety: one thread may Append while any number of others call Read,
// size() and bytes(). A record becomes visible to them (counted by size(),
// readable) only once Append has written and fdatasync'ed all of it, so a reader
// never sees a torn record. TruncateTo, the move and destruction must not run
// concurrently with any other call.
#pragma once

#include <cstdint>
#include <mutex>
#include <string>
#include <vector>

#include "common/core/status.h"
#include "common/store/trajectory.h"

namespace law::store {

class TrajectoryStore {
 public:
  ~TrajectoryStore();
  TrajectoryStore(TrajectoryStore&& other) noexcept;
  TrajectoryStore& operator=(TrajectoryStore&&) = delete;

  // Opens (creating if needed) the log at `path`. `dropped_bytes`, if given,
  // receives how many bytes of a torn tail were cut off; `keys`, if given,
  // receives every valid record's key in store order, read as the scan passes
  // (no second pass over the file; a record whose key does not decode is an
  // error naming it).
  static core::Result<TrajectoryStore> Open(const std::string& path, uint64_t* dropped_bytes = nullptr,
                                            std::vector<TrajectoryKey>* keys = nullptr);
  // For inspection: never creates, cuts or appends (`dropped_bytes` = the torn
  // tail that Open would cut).
  static core::Result<TrajectoryStore> OpenReadOnly(const std::string& path, uint64_t* dropped_bytes = nullptr,
                                                    std::vector<TrajectoryKey>* keys = nullptr);

  // Appends one record and makes it durable (fdatasync) before returning. One
  // appending thread at a time.
  core::Status Append(std::string_view payload);
  // Appends the records in order with one fdatasync for all of them; none is
  // visible to readers (or counted) before all are durable.
  core::Status AppendBatch(const std::vector<std::string_view>& payloads);
  // Any thread, concurrently with Append.
  core::Result<std::string> Read(size_t index) const;
  size_t size() const;
  uint64_t bytes() const;
  // Drops every record after the first `count` (resume from a checkpoint).
  core::Status TruncateTo(size_t count);
  const std::string& path() const { return path_; }

 private:
  TrajectoryStore(std::string path, int fd) : path_(std::move(path)), fd_(fd) {}
  static core::Result<TrajectoryStore> OpenImpl(const std::string& path, bool read_only, uint64_t* dropped,
                                                std::vector<TrajectoryKey>* keys);
  // Constant after construction.
  std::string path_;
  int fd_ = -1;
  bool read_only_ = false;
  // State below is protected by mu_; only the appending thread (or TruncateTo)
  // changes it, after the bytes it publishes are on disk.
  mutable std::mutex mu_;
  std::vector<uint64_t> offsets_;  // start of each record
  uint64_t end_ = 0;               // end of the last valid record
};

}  // namespace law::store
