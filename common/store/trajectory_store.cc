#include "common/store/trajectory_store.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

#include "common/core/fileio.h"
#include "common/core/log.h"

namespace law::store {
namespace {

constexpr uint32_t kMagic = 0x4C415754;  // "LAWT"
constexpr uint32_t kMaxRecord = 1u << 30;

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
    : path_(std::move(o.path_)), fd_(o.fd_), offsets_(std::move(o.offsets_)), end_(o.end_) {
  o.fd_ = -1;
}

core::Result<TrajectoryStore> TrajectoryStore::Open(const std::string& path, uint64_t* dropped) {
  int fd = ::open(path.c_str(), O_RDWR | O_CREAT, 0644);
  if (fd < 0) return core::Status::IoError("cannot open trajectory store '{}': {}", path, std::strerror(errno));
  TrajectoryStore s(path, fd);
  struct stat st;
  if (::fstat(fd, &st) != 0) return core::Status::IoError("cannot stat '{}': {}", path, std::strerror(errno));
  const uint64_t size = static_cast<uint64_t>(st.st_size);
  uint64_t off = 0;
  std::string payload;
  while (off + 12 <= size) {
    uint32_t h[3];
    if (!PRead(fd, h, 12, off) || h[0] != kMagic || h[1] > kMaxRecord || off + 12 + h[1] > size) break;
    payload.resize(h[1]);
    if (!PRead(fd, payload.data(), h[1], off + 12) || core::Crc32(payload) != h[2]) break;
    s.offsets_.push_back(off);
    off += 12 + h[1];
  }
  s.end_ = off;
  if (off < size) {
    core::Logger("store")->warn("{}: cutting a damaged or torn tail of {} bytes after {} valid records", path, size - off,
                                s.offsets_.size());
    if (::ftruncate(fd, static_cast<off_t>(off)) != 0)
      return core::Status::IoError("cannot truncate '{}': {}", path, std::strerror(errno));
  }
  if (dropped) *dropped = size - off;
  return s;
}

core::Status TrajectoryStore::Append(const std::string& payload) {
  if (payload.size() > kMaxRecord) return core::Status::InvalidArgument("record of {} bytes exceeds {}", payload.size(), kMaxRecord);
  uint32_t h[3] = {kMagic, static_cast<uint32_t>(payload.size()), core::Crc32(payload)};
  std::string buf(reinterpret_cast<const char*>(h), 12);
  buf += payload;
  size_t done = 0;
  while (done < buf.size()) {
    ssize_t w = ::pwrite(fd_, buf.data() + done, buf.size() - done, static_cast<off_t>(end_ + done));
    if (w < 0) {
      if (errno == EINTR) continue;
      return core::Status::IoError("append to '{}' failed: {}", path_, std::strerror(errno));
    }
    done += static_cast<size_t>(w);
  }
  if (::fdatasync(fd_) != 0) return core::Status::IoError("fdatasync of '{}' failed: {}", path_, std::strerror(errno));
  offsets_.push_back(end_);
  end_ += buf.size();
  return core::Status::Ok();
}

core::Result<std::string> TrajectoryStore::Read(size_t index) const {
  if (index >= offsets_.size()) return core::Status::InvalidArgument("record {} of {}", index, offsets_.size());
  uint32_t h[3];
  if (!PRead(fd_, h, 12, offsets_[index])) return core::Status::IoError("read of record {} in '{}' failed", index, path_);
  std::string payload(h[1], '\0');
  if (!PRead(fd_, payload.data(), h[1], offsets_[index] + 12) || core::Crc32(payload) != h[2])
    return core::Status::Corruption("{}: record {} changed on disk (CRC mismatch)", path_, index);
  return payload;
}

core::Status TrajectoryStore::TruncateTo(size_t count) {
  if (count > offsets_.size()) return core::Status::InvalidArgument("cannot keep {} of {} records", count, offsets_.size());
  if (count == offsets_.size()) return core::Status::Ok();
  end_ = offsets_[count];
  offsets_.resize(count);
  if (::ftruncate(fd_, static_cast<off_t>(end_)) != 0 || ::fdatasync(fd_) != 0)
    return core::Status::IoError("cannot truncate '{}': {}", path_, std::strerror(errno));
  return core::Status::Ok();
}

}  // namespace law::store
