#include "common/store/trajectory_store.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>

#include "common/core/crash_point.h"
#include "common/core/fileio.h"
#include "common/core/framing.h"
#include "common/core/log.h"

namespace law::store {
namespace {

constexpr uint32_t kMagic = core::FourCC("LAWT");
constexpr uint32_t kVersion = 1;
constexpr uint64_t kMaxRecord = 1ull << 30;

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

}  // namespace

TrajectoryStore::~TrajectoryStore() {
  if (fd_ >= 0) ::close(fd_);
}

TrajectoryStore::TrajectoryStore(TrajectoryStore&& o) noexcept
    : path_(std::move(o.path_)), fd_(o.fd_), read_only_(o.read_only_), offsets_(std::move(o.offsets_)), end_(o.end_) {
  o.fd_ = -1;
}

size_t TrajectoryStore::size() const {
  std::lock_guard<std::mutex> lock(mu_);
  return offsets_.size();
}

uint64_t TrajectoryStore::bytes() const {
  std::lock_guard<std::mutex> lock(mu_);
  return end_;
}

core::Result<TrajectoryStore> TrajectoryStore::Open(const std::string& path, uint64_t* dropped,
                                                    std::vector<TrajectoryKey>* keys) {
  return OpenImpl(path, false, dropped, keys);
}

core::Result<TrajectoryStore> TrajectoryStore::OpenReadOnly(const std::string& path, uint64_t* dropped,
                                                            std::vector<TrajectoryKey>* keys) {
  return OpenImpl(path, true, dropped, keys);
}

core::Result<TrajectoryStore> TrajectoryStore::OpenImpl(const std::string& path, bool read_only, uint64_t* dropped,
                                                        std::vector<TrajectoryKey>* keys) {
  int fd = read_only ? ::open(path.c_str(), O_RDONLY) : ::open(path.c_str(), O_RDWR | O_CREAT, 0644);
  if (fd < 0) return core::Status::IoError("cannot open trajectory store '{}': {}", path, std::strerror(errno));
  TrajectoryStore s(path, fd);
  s.read_only_ = read_only;
  struct stat st;
  if (::fstat(fd, &st) != 0) return core::Status::IoError("cannot stat '{}': {}", path, std::strerror(errno));
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  uint64_t off = 0;
  std::string payload;
  char header[core::kFrameHeaderSize];
  while (off + core::kFrameHeaderSize <= size) {
    if (!PRead(fd, header, sizeof(header), off)) break;
    auto h = core::DecodeFrameHeader(std::string_view(header, sizeof(header)), kMagic, kVersion, path);
    if (!h.ok() || h->length > kMaxRecord || off + core::kFrameHeaderSize + h->length > size) break;
    payload.resize(h->length);
    if (!PRead(fd, payload.data(), h->length, off + core::kFrameHeaderSize) ||
        !core::CheckFramePayload(*h, payload, path).ok())
      break;
    if (keys) {
      LAW_ASSIGN_OR_RETURN(auto k, DecodeTrajectoryKey(payload, fmt::format("{}: record {}", path, s.offsets_.size())));
      keys->push_back(std::move(k));
    }
    s.offsets_.push_back(off);
    off += core::kFrameHeaderSize + h->length;
  }
  s.end_ = off;
  if (off < size && !read_only) {
    core::Logger("store")->warn("{}: cutting a damaged or torn tail of {} bytes after {} valid records", path,
                                size - off, s.offsets_.size());
    if (::ftruncate(fd, static_cast<off_t>(off)) != 0)
      return core::Status::IoError("cannot truncate '{}': {}", path, std::strerror(errno));
  }
  if (dropped) *dropped = size - off;
  return s;
}

core::Status TrajectoryStore::Append(std::string_view payload) { return AppendBatch({payload}); }

core::Status TrajectoryStore::AppendBatch(const std::vector<std::string_view>& payloads) {
  if (read_only_) return core::Status::InvalidArgument("{} is open read-only", path_);
  for (auto p : payloads)
    if (p.size() > kMaxRecord)
      return core::Status::InvalidArgument("record of {} bytes exceeds {}", p.size(), kMaxRecord);
  auto write_all = [&](const char* data, size_t size, uint64_t at) -> core::Status {
    size_t done = 0;
    while (done < size) {
      ssize_t w = ::pwrite(fd_, data + done, size - done, static_cast<off_t>(at + done));
      if (w < 0) {
        if (errno == EINTR) continue;
        return core::Status::IoError("append to '{}' failed: {}", path_, std::strerror(errno));
      }
      done += static_cast<size_t>(w);
    }
    return core::Status::Ok();
  };
  // Each record: its header, then its payload from where it is (no copy);
  // one fdatasync for the batch, after which the records become visible.
  const uint64_t start = bytes();  // only this thread moves it
  uint64_t end = start;
  std::vector<uint64_t> offsets;
  for (auto p : payloads) {
    const std::string header = core::EncodeFrameHeader(kMagic, kVersion, p);
    LAW_RETURN_IF_ERROR(write_all(header.data(), header.size(), end));
    // Crash tests tear a record here: its header and half its payload on disk, then SIGKILL.
    const size_t half = p.size() / 2;
    LAW_RETURN_IF_ERROR(write_all(p.data(), half, end + header.size()));
    core::CrashPoint("store.append.torn");
    LAW_RETURN_IF_ERROR(write_all(p.data() + half, p.size() - half, end + header.size() + half));
    offsets.push_back(end);
    end += header.size() + p.size();
  }
  if (::fdatasync(fd_) != 0) return core::Status::IoError("fdatasync of '{}' failed: {}", path_, std::strerror(errno));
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
  if (::ftruncate(fd_, static_cast<off_t>(end_)) != 0 || ::fdatasync(fd_) != 0)
    return core::Status::IoError("cannot truncate '{}': {}", path_, std::strerror(errno));
  return core::Status::Ok();
}

}  // namespace law::store
