#include "common/store/trajectory_store.h"

#include <fcntl.h>
#include <linux/magic.h>
#include <sys/stat.h>
#include <sys/vfs.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <optional>

#include "common/core/crash_point.h"
#include "common/core/fileio.h"
#include "common/core/framing.h"
#include "common/core/log.h"

namespace law::store {
namespace {

constexpr uint32_t kMagic = core::FourCC("LAWT");
constexpr uint32_t kVersion = 1;
constexpr uint64_t kMaxRecord = 1ull << 30;
constexpr uint64_t kBlock = 4096;        // batch alignment, and O_DIRECT's for offsets, sizes and memory
constexpr size_t kStaging = 8u << 20;    // direct writes go out in pieces of this size
constexpr size_t kScanChunk = 1u << 20;  // resynchronisation reads the file in pieces of this size

uint64_t RoundUp(uint64_t v) { return (v + kBlock - 1) / kBlock * kBlock; }

bool PRead(int fd, void* buf, size_t n, uint64_t off) {
  auto* p = static_cast<char*>(buf);
  while (n > 0) {
    ssize_t r = ::pread(fd, p, n, static_cast<off_t>(off));
    if (r <= 0) {
      if (r < 0 && errno == EINTR) continue;
      return false;
    }
    p += r;
    n -= static_cast<size_t>(r);
    off += static_cast<uint64_t>(r);
  }
  return true;
}

// Writes all of [data, data + size) at `at`; false with errno set on failure.
bool PWrite(int fd, const char* data, size_t size, uint64_t at) {
  size_t done = 0;
  while (done < size) {
    ssize_t w = ::pwrite(fd, data + done, size - done, static_cast<off_t>(at + done));
    if (w < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    done += static_cast<size_t>(w);
  }
  return true;
}

// Whether a whole valid frame starts at `off` (header and payload CRCs); its
// payload is left in *payload.
bool FrameAt(int fd, uint64_t off, uint64_t size, const std::string& path, std::string* payload) {
  char header[core::kFrameHeaderSize];
  if (off + sizeof(header) > size || !PRead(fd, header, sizeof(header), off)) return false;
  auto h = core::DecodeFrameHeader(std::string_view(header, sizeof(header)), kMagic, kVersion, path);
  if (!h.ok() || h->length > kMaxRecord || off + sizeof(header) + h->length > size) return false;
  payload->resize(h->length);
  return PRead(fd, payload->data(), h->length, off + sizeof(header)) &&
         core::CheckFramePayload(*h, *payload, path).ok();
}

// Whether a damaged record (not a torn one) starts at `off`: a frame whose
// header verifies and whose payload lies wholly in the file, with a payload CRC
// that fails over a payload whose last byte is there (not zero). An append cut
// short leaves the frame's end missing, or zeros (the rest of a direct write's
// block); a record ends with its schema_version field, never a zero byte.
// *end: where the frame ends.
bool DamagedFrameAt(int fd, uint64_t off, uint64_t size, const std::string& path, uint64_t* end) {
  char header[core::kFrameHeaderSize];
  if (off + sizeof(header) > size || !PRead(fd, header, sizeof(header), off)) return false;
  auto h = core::DecodeFrameHeader(std::string_view(header, sizeof(header)), kMagic, kVersion, path);
  if (!h.ok() || h->length == 0 || h->length > kMaxRecord || off + sizeof(header) + h->length > size) return false;
  std::string payload(h->length, '\0');
  if (!PRead(fd, payload.data(), h->length, off + sizeof(header))) return false;
  if (core::CheckFramePayload(*h, payload, path).ok() || payload.back() == '\0') return false;
  *end = off + sizeof(header) + h->length;
  return true;
}

// Whether [off, min(the next block boundary, size)) is all zeros: the padding after a batch.
bool PaddingAt(int fd, uint64_t off, uint64_t size) {
  const uint64_t end = std::min(RoundUp(off + 1), size);
  if (off % kBlock == 0 || end <= off) return false;
  std::string b(end - off, '\1');
  return PRead(fd, b.data(), b.size(), off) && b.find_first_not_of('\0') == std::string::npos;
}

// The offset of the first valid frame at or after `from`, or `size` if none:
// looks for the magic, then checks the header CRC and the payload CRC.
uint64_t NextFrame(int fd, uint64_t from, uint64_t size, const std::string& path, std::string* payload) {
  std::string chunk;
  for (uint64_t at = from; at < size; at += kScanChunk) {
    const size_t n = static_cast<size_t>(std::min<uint64_t>(kScanChunk + 3, size - at));  // +3: a magic across chunks
    chunk.resize(n);
    if (!PRead(fd, chunk.data(), n, at)) return size;
    const size_t starts = std::min(n, kScanChunk);  // frames starting in this chunk
    for (size_t i = 0; i < starts; ++i) {
      const auto* hit = static_cast<const char*>(std::memchr(chunk.data() + i, 'L', starts - i));
      if (!hit) break;
      i = static_cast<size_t>(hit - chunk.data());
      if (i + 4 <= n && std::memcmp(hit, "LAWT", 4) == 0 && FrameAt(fd, at + i, size, path, payload)) return at + i;
    }
  }
  return size;
}

std::string AckedPath(const std::string& path) { return path + ".acked"; }

// PATH.acked's end, or nullopt (missing, or not 8 bytes and their CRC: warned).
std::optional<uint64_t> ReadAcked(const std::string& path) {
  const std::string p = AckedPath(path);
  if (::access(p.c_str(), F_OK) != 0) return std::nullopt;
  auto bytes = core::ReadFile(p);
  if (bytes.ok() && bytes->size() == 12) {
    uint64_t end = 0;
    uint32_t crc = 0;
    std::memcpy(&end, bytes->data(), 8);
    std::memcpy(&crc, bytes->data() + 8, 4);
    if (core::Crc32(std::string_view(bytes->data(), 8)) == crc) return end;
  }
  core::Logger("store")->warn("{}: not an acknowledged length (8 bytes and their CRC-32): ignored", p);
  return std::nullopt;
}

}  // namespace

void TrajectoryStore::NoteDurable(uint64_t end, bool sync) {
  if (acked_fd_ < 0) return;
  char b[12];
  std::memcpy(b, &end, 8);
  const uint32_t crc = core::Crc32(std::string_view(b, 8));
  std::memcpy(b + 8, &crc, 4);
  if (!PWrite(acked_fd_, b, sizeof(b), 0) || (sync && ::fdatasync(acked_fd_) != 0))
    core::Logger("store")->warn("{}: {}", AckedPath(path_), std::strerror(errno));
}

std::string StoreScan::Describe() const {
  std::string s;
  if (damaged_records)
    s += fmt::format("skipped {} damaged record(s) ({} bytes, kept in the file; the records after them are intact)",
                     damaged_records, damaged_bytes);
  if (torn_tail_bytes)
    s += fmt::format("{}a torn tail of {} bytes (a crash mid-append)", s.empty() ? "" : "; ", torn_tail_bytes);
  if (lost_acked_bytes)
    s += fmt::format("{}{} acknowledged bytes beyond the file's end are gone", s.empty() ? "" : "; ", lost_acked_bytes);
  return s;
}

void TrajectoryStore::FreeDeleter::operator()(char* p) const { std::free(p); }

TrajectoryStore::~TrajectoryStore() {
  if (fd_ >= 0) ::close(fd_);
  if (direct_fd_ >= 0) ::close(direct_fd_);
  if (acked_fd_ >= 0) ::close(acked_fd_);
}

TrajectoryStore::TrajectoryStore(TrajectoryStore&& o) noexcept
    : path_(std::move(o.path_)),
      fd_(o.fd_),
      direct_fd_(o.direct_fd_),
      acked_fd_(o.acked_fd_),
      read_only_(o.read_only_),
      scan_(o.scan_),
      staging_(std::move(o.staging_)),
      offsets_(std::move(o.offsets_)),
      end_(o.end_) {
  o.fd_ = o.direct_fd_ = o.acked_fd_ = -1;
}

size_t TrajectoryStore::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return offsets_.size();
}

uint64_t TrajectoryStore::bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return end_;
}

core::Result<TrajectoryStore> TrajectoryStore::Open(const std::string& path, std::vector<TrajectoryKey>* keys,
                                                    bool direct_io) {
  return OpenImpl(path, false, keys, direct_io);
}

core::Result<TrajectoryStore> TrajectoryStore::OpenReadOnly(const std::string& path, std::vector<TrajectoryKey>* keys) {
  return OpenImpl(path, true, keys, false);
}

core::Result<TrajectoryStore> TrajectoryStore::OpenImpl(const std::string& path, bool read_only,
                                                        std::vector<TrajectoryKey>* keys, bool direct_io) {
  const bool existed = ::access(path.c_str(), F_OK) == 0;
  int fd = read_only ? ::open(path.c_str(), O_RDONLY) : ::open(path.c_str(), O_RDWR | O_CREAT, 0644);
  if (fd < 0) return core::Status::IoError("cannot open trajectory store '{}': {}", path, std::strerror(errno));
  if (!existed && !read_only) {  // a new file's name is in the directory: sync it, or a power loss can lose it
    if (auto st = core::SyncDirectoryOf(path); !st.ok()) {
      ::close(fd);
      return st;
    }
  }
  TrajectoryStore s(path, fd);
  s.read_only_ = read_only;
  struct stat st;
  if (::fstat(fd, &st) != 0) return core::Status::IoError("cannot stat '{}': {}", path, std::strerror(errno));
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  uint64_t off = 0, valid_end = 0;  // valid_end: after the last valid record or padding
  std::string payload;
  while (off < size) {
    if (FrameAt(fd, off, size, path, &payload)) {
      if (keys) {
        LAW_ASSIGN_OR_RETURN(auto k,
                             DecodeTrajectoryKey(payload, fmt::format("{}: record {}", path, s.offsets_.size())));
        keys->push_back(std::move(k));
      }
      s.offsets_.push_back(off);
      off = valid_end = off + core::kFrameHeaderSize + payload.size();
      continue;
    }
    if (PaddingAt(fd, off, size)) {
      off = valid_end = std::min(RoundUp(off), size);
      continue;
    }
    // Damage or a torn tail: whatever lies before the next valid frame.
    uint64_t next = NextFrame(fd, off + 1, size, path, &payload);
    if (next >= size) {
      // Nothing valid after it. Bit rot in the last record is damage (kept,
      // counted, reported), not a torn tail to cut silently.
      uint64_t frame_end = 0;
      if (!DamagedFrameAt(fd, off, size, path, &frame_end)) break;
      next = std::min(RoundUp(frame_end), size);
      s.scan_.damaged_records++;
      s.scan_.damaged_bytes += next - off;
      core::Logger("store")->warn("{}: bytes {}..{} (the last record, {} of them) are damaged: kept, skipped", path,
                                  off, next, s.offsets_.size());
      off = valid_end = next;
      continue;
    }
    s.scan_.damaged_records++;
    s.scan_.damaged_bytes += next - off;
    core::Logger("store")->warn("{}: bytes {}..{} before record {} are damaged: skipped", path, off, next,
                                s.offsets_.size());
    off = next;
  }
  // Acknowledged bytes are never a torn tail: what does not verify before the
  // noted durable end is damage (kept; appends go after it).
  // (A new log has none: a note left from a removed one is not its.)
  if (const auto acked = existed ? ReadAcked(path) : std::nullopt; acked && *acked > valid_end) {
    const uint64_t damaged_end = std::min(*acked, size);
    if (damaged_end > valid_end) {
      s.scan_.damaged_records++;
      s.scan_.damaged_bytes += damaged_end - valid_end;
      core::Logger("store")->warn(
          "{}: bytes {}..{} after record {} were acknowledged durable but do not verify: damage, kept, skipped "
          "(not cut as a torn tail)",
          path, valid_end, damaged_end, s.offsets_.size());
      valid_end = std::min(RoundUp(damaged_end), size);
    }
    if (*acked > size) {
      s.scan_.lost_acked_bytes = *acked - size;
      core::Logger("store")->error("{}: {} bytes were acknowledged durable but the file ends at {}: they are gone",
                                   path, *acked - size, size);
    }
  }
  s.end_ = valid_end;
  s.scan_.torn_tail_bytes = size - valid_end;
  if (s.scan_.torn_tail_bytes && !read_only) {
    core::Logger("store")->warn("{}: cutting a torn tail of {} bytes after {} valid records", path,
                                s.scan_.torn_tail_bytes, s.offsets_.size());
    if (::ftruncate(fd, static_cast<off_t>(valid_end)) != 0)
      return core::Status::IoError("cannot truncate '{}': {}", path, std::strerror(errno));
  }
  // Direct writes where they spare a copy into the page cache: not on tmpfs,
  // whose pages are the file (there O_DIRECT is one more copy, from staging).
  struct statfs fs;
  const bool tmpfs = ::fstatfs(fd, &fs) == 0 && fs.f_type == TMPFS_MAGIC;
  if (!read_only && direct_io && !tmpfs) s.direct_fd_ = ::open(path.c_str(), O_WRONLY | O_DIRECT);  // -1: refused
  if (!read_only) {
    s.acked_fd_ = ::open(AckedPath(path).c_str(), O_WRONLY | O_CREAT, 0644);
    if (s.acked_fd_ < 0) return core::Status::IoError("cannot open '{}': {}", AckedPath(path), std::strerror(errno));
    s.NoteDurable(s.end_, /*sync=*/true);  // what this scan found is what is durable now
  }
  return s;
}

core::Status TrajectoryStore::Append(std::string_view payload) { return AppendBatch({payload}); }

core::Status TrajectoryStore::WriteBuffered(const std::vector<std::string_view>& payloads, uint64_t start, uint64_t end,
                                            int* err) {
  uint64_t at = start;
  bool ok = true;
  for (auto p : payloads) {
    const std::string header = core::EncodeFrameHeader(kMagic, kVersion, p);
    const size_t half = p.size() / 2;
    // Crash tests tear a record here: its header and half its payload on disk, then SIGKILL.
    ok = PWrite(fd_, header.data(), header.size(), at) && PWrite(fd_, p.data(), half, at + header.size());
    core::CrashPoint("store.append.torn");
    ok = ok && PWrite(fd_, p.data() + half, p.size() - half, at + header.size() + half);
    if (!ok) break;
    at += header.size() + p.size();
  }
  if (ok && core::FailPoint("store.write")) {  // fault tests: a write that fails (a full disk)
    errno = ENOSPC;
    ok = false;
  }
  const std::string zeros(end - at, '\0');
  if (ok && PWrite(fd_, zeros.data(), zeros.size(), at)) return core::Status::Ok();
  *err = errno;
  return core::Status::IoError("append to '{}' failed: {}", path_, std::strerror(errno));
}

core::Status TrajectoryStore::WriteDirect(const std::vector<std::string_view>& payloads, uint64_t start, uint64_t end,
                                          int* err) {
  if (!staging_) {
    void* p = nullptr;
    if (::posix_memalign(&p, kBlock, kStaging) != 0) return core::Status::IoError("no memory for {}", path_);
    staging_.reset(static_cast<char*>(p));
  }
  uint64_t at = start;  // file offset of staging_[0]
  size_t staged = 0;
  // Sends the staged bytes out, padded with zeros to a whole block.
  auto flush = [&]() {
    const size_t n = static_cast<size_t>(RoundUp(staged));
    std::memset(staging_.get() + staged, 0, n - staged);
    if (!PWrite(direct_fd_, staging_.get(), n, at)) return false;
    at += n;
    staged = 0;
    return true;
  };
  auto stage = [&](const char* data, size_t n) {
    while (n > 0) {
      const size_t k = std::min(n, kStaging - staged);
      std::memcpy(staging_.get() + staged, data, k);
      staged += k;
      data += k;
      n -= k;
      if (staged == kStaging && !flush()) return false;
    }
    return true;
  };
  bool ok = true;
  for (auto p : payloads) {
    const std::string header = core::EncodeFrameHeader(kMagic, kVersion, p);
    const size_t half = p.size() / 2;
    ok = stage(header.data(), header.size()) && stage(p.data(), half);
    // Crash tests tear a record here (see WriteBuffered): what is staged goes to disk first.
    if (ok && core::CrashPointArmed("store.append.torn")) {
      // The partial last block stays staged too, so the rest of the record follows it.
      const size_t whole = staged / kBlock * kBlock, rest = staged - whole;
      const std::string tail(staging_.get() + whole, rest);
      ok = flush();
      if (rest) {
        at -= kBlock;
        std::memcpy(staging_.get(), tail.data(), rest);
        staged = rest;
      }
    }
    core::CrashPoint("store.append.torn");
    ok = ok && stage(p.data() + half, p.size() - half);
    if (!ok) break;
  }
  if (ok && staged > 0) ok = flush();
  if (ok && core::FailPoint("store.write")) {  // fault tests: a write that fails (a full disk)
    errno = ENOSPC;
    ok = false;
  }
  if (ok && at == end) return core::Status::Ok();
  *err = errno;
  return core::Status::IoError("append to '{}' failed: {}", path_, std::strerror(errno));
}

core::Status TrajectoryStore::AppendBatch(const std::vector<std::string_view>& payloads) {
  if (read_only_) return core::Status::InvalidArgument("{} is open read-only", path_);
  for (auto p : payloads)
    if (p.size() > kMaxRecord)
      return core::Status::InvalidArgument("record of {} bytes exceeds {}", p.size(), kMaxRecord);
  // The batch starts on a block boundary (a file from before padding ends
  // anywhere: the gap is padded first) and ends padded to one.
  const uint64_t end_before = bytes();  // only this thread moves it
  const uint64_t start = RoundUp(end_before);
  std::vector<uint64_t> offsets;
  uint64_t end = start;
  for (auto p : payloads) {
    offsets.push_back(end);
    end += core::kFrameHeaderSize + p.size();
  }
  end = RoundUp(end);
  if (start > end_before) {
    const std::string zeros(start - end_before, '\0');
    if (!PWrite(fd_, zeros.data(), zeros.size(), end_before))
      return core::Status::IoError("append to '{}' failed: {}", path_, std::strerror(errno));
  }
  int err = 0;
  core::Status st = core::Status::Ok();
  if (direct_fd_ >= 0) {
    st = WriteDirect(payloads, start, end, &err);
    if (!st.ok() && err == EINVAL) {  // the file system takes O_DIRECT opens but not these writes
      core::Logger("store")->info("{}: direct writes refused ({}), writing through the page cache", path_,
                                  std::strerror(err));
      ::close(direct_fd_);
      direct_fd_ = -1;
    }
  }
  if (direct_fd_ < 0) st = WriteBuffered(payloads, start, end, &err);
  if (!st.ok()) {
    // Take back what the failed batch wrote (it frees the space a full disk needs).
    if (::ftruncate(fd_, static_cast<off_t>(end_before)) != 0)
      return st.WithContext(fmt::format("and cutting the file back to {} bytes failed", end_before));
    return st;
  }
  const bool synced = core::FailPoint("store.fdatasync") ? (errno = EIO, false) : ::fdatasync(fd_) == 0;
  if (!synced) {
    // Not durable, so not counted: and not left beyond the end either, where a
    // later Open would find the frames intact and adopt records that were
    // never acked (and are sent again: duplicates).
    const int e = errno;
    const core::Status st = core::Status::IoError("fdatasync of '{}' failed: {}", path_, std::strerror(e));
    if (::ftruncate(fd_, static_cast<off_t>(end_before)) != 0)
      return st.WithContext(fmt::format("and cutting the file back to {} bytes failed", end_before));
    return st;
  }
  NoteDurable(end, /*sync=*/false);  // before the caller acks: behind the log at worst, never ahead
  std::lock_guard<std::mutex> lock(mu_);
  offsets_.insert(offsets_.end(), offsets.begin(), offsets.end());
  end_ = end;
  return core::Status::Ok();
}

core::Result<std::string> TrajectoryStore::Read(size_t index) const {
  uint64_t offset = 0;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (index >= offsets_.size()) return core::Status::InvalidArgument("record {} of {}", index, offsets_.size());
    offset = offsets_[index];
  }
  const std::string origin = fmt::format("{}: record {}", path_, index);
  char header[core::kFrameHeaderSize];
  if (!PRead(fd_, header, sizeof(header), offset))
    return core::Status::IoError("{}: read failed: {}", origin, std::strerror(errno));
  LAW_ASSIGN_OR_RETURN(auto h,
                       core::DecodeFrameHeader(std::string_view(header, sizeof(header)), kMagic, kVersion, origin));
  std::string payload(h.length, '\0');
  if (!PRead(fd_, payload.data(), h.length, offset + core::kFrameHeaderSize))
    return core::Status::IoError("{}: read failed: {}", origin, std::strerror(errno));
  LAW_RETURN_IF_ERROR(core::CheckFramePayload(h, payload, origin + " changed on disk"));
  return payload;
}

core::Status TrajectoryStore::TruncateTo(size_t count) {
  if (read_only_) return core::Status::InvalidArgument("{} is open read-only", path_);
  std::lock_guard<std::mutex> lock(mu_);
  if (count > offsets_.size())
    return core::Status::InvalidArgument("cannot keep {} of {} records", count, offsets_.size());
  if (count == offsets_.size()) return core::Status::Ok();
  end_ = offsets_[count];
  offsets_.resize(count);
  NoteDurable(end_, /*sync=*/true);  // first: the noted end never lies beyond the log
  if (::ftruncate(fd_, static_cast<off_t>(end_)) != 0 || ::fdatasync(fd_) != 0)
    return core::Status::IoError("cannot truncate '{}': {}", path_, std::strerror(errno));
  return core::Status::Ok();
}

}  // namespace law::store
