// The learner's durable trajectory store: an append-only log of records, each a
// core framing frame (magic "LAWT", version 1, length, CRCs, payload). Opening
// scans and verifies every record (and can hand back every record's key on the
// way). Only a torn tail (a crash mid-append: no valid record after it) is cut
// off; a damaged record inside the file (bit rot) is skipped, the framing
// resynchronised on the next valid header, counted and reported, and stays in
// the file untouched, so no valid record after it is ever lost.
// Dedup by (actor, run, seq) is the caller's (it knows the keys).
//
// What was made durable is also noted beside the log (PATH.acked: the end of
// the last batch fdatasync'ed, 8 bytes and their CRC-32, rewritten after each
// batch without a sync of its own: a crash can leave it behind, never ahead
// of the log). Bytes before that end were acknowledged to their senders, so
// whatever there does not verify at Open (a flipped header, a zeroed last
// byte) is damage, counted and kept, never cut as a torn tail; an end beyond
// the file's is acknowledged data lost (lost_acked_bytes). A missing or
// unreadable PATH.acked (a store from before it) leaves the scan as it was.
//
// Each batch of appends starts on a 4 KiB boundary and is padded with zeros to
// the next one (padding is not damage), so appends can go through O_DIRECT
// where the file system takes it: staged in an aligned buffer, written in whole
// blocks that hold no published record, past the page cache (on the project's
// test VM, buffered writes plus fdatasync reached a third of the disk's
// direct-write rate). Where O_DIRECT is refused, or on tmpfs (where it would
// only add the staging copy), plain writes lay out the same bytes. Files
// without padding (written before it) read the same.
//
// Thread safety: one thread may Append while any number of others call Read,
// size() and bytes(). A record becomes visible to them (counted by size(),
// readable) only once Append has written and fdatasync'ed all of it, so a reader
// never sees a torn record. TruncateTo, the move and destruction must not run
// concurrently with any other call.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "common/core/status.h"
#include "common/store/trajectory.h"

namespace law::store {

// What opening found besides the valid records.
struct StoreScan {
  uint64_t torn_tail_bytes = 0;   // after the last valid record: cut by Open, only reported by OpenReadOnly
  uint64_t damaged_records = 0;   // stretches between valid records that fail their CRCs: skipped, kept
  uint64_t damaged_bytes = 0;     // their total length
  uint64_t lost_acked_bytes = 0;  // acknowledged (PATH.acked) beyond the file's end: gone
  std::string Describe() const;   // one line, "" when there is nothing to say
};

class TrajectoryStore {
 public:
  ~TrajectoryStore();
  TrajectoryStore(TrajectoryStore&& other) noexcept;
  TrajectoryStore& operator=(TrajectoryStore&&) = delete;

  // Opens (creating if needed) the log at `path`; scan() then says what was
  // cut and skipped. `keys`, if given, receives every valid record's key in
  // store order, read as the scan passes (no second pass over the file; a
  // record with valid CRCs whose key does not decode is an error naming it).
  // `direct_io` false: never O_DIRECT (for file systems that take it badly).
  static core::Result<TrajectoryStore> Open(const std::string& path, std::vector<TrajectoryKey>* keys = nullptr,
                                            bool direct_io = true);
  // For inspection: never creates, cuts or appends (scan().torn_tail_bytes =
  // the torn tail that Open would cut).
  static core::Result<TrajectoryStore> OpenReadOnly(const std::string& path,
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
  const StoreScan& scan() const { return scan_; }
  bool direct_io() const { return direct_fd_ >= 0; }

 private:
  struct FreeDeleter {
    void operator()(char* p) const;
  };
  TrajectoryStore(std::string path, int fd) : path_(std::move(path)), fd_(fd) {}
  static core::Result<TrajectoryStore> OpenImpl(const std::string& path, bool read_only,
                                                std::vector<TrajectoryKey>* keys, bool direct_io);
  // Write the batch's frames from `start` (block-aligned) up to the padded end;
  // the returned status's code is kIoError with errno in *err on a failed write.
  core::Status WriteBuffered(const std::vector<std::string_view>& payloads, uint64_t start, uint64_t end, int* err);
  core::Status WriteDirect(const std::vector<std::string_view>& payloads, uint64_t start, uint64_t end, int* err);
  // Constant after construction (direct_fd_ may close once, if the file system refuses a direct write).
  std::string path_;
  int fd_ = -1;
  int direct_fd_ = -1;  // O_DIRECT, appends only
  int acked_fd_ = -1;   // PATH.acked (not read-only)
  // PATH.acked := `end` (durably when `sync`); a failure is logged: the scan then trusts less.
  void NoteDurable(uint64_t end, bool sync);
  bool read_only_ = false;
  StoreScan scan_;
  std::unique_ptr<char, FreeDeleter> staging_;  // the appending thread's aligned buffer (direct I/O)
  // State below is protected by mu_; only the appending thread (or TruncateTo)
  // changes it, after the bytes it publishes are on disk.
  mutable std::mutex mu_;
  std::vector<uint64_t> offsets_;  // start of each record
  uint64_t end_ = 0;               // end of the last valid record and its padding: where the next append goes
};

}  // namespace law::store
