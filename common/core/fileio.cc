#include "common/core/fileio.h"

#include <fcntl.h>
#include <isa-l/crc.h>
#include <unistd.h>
#include <zlib.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>

#include "common/core/crash_point.h"

namespace law::core {

Result<std::string> ReadFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return Status::NotFound("cannot open '{}': {}", path, std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) return Status::IoError("read of '{}' failed", path);
  return ss.str();
}

Status WriteFileAtomic(const std::string& path, std::string_view data, std::string_view crash_point) {
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  if (fd < 0) return Status::IoError("cannot create '{}': {}", tmp, std::strerror(errno));
  size_t off = 0;
  while (off < data.size()) {
    const size_t half = data.size() / 2;
    if (!crash_point.empty() && off == half) CrashPoint(crash_point);
    ssize_t n = ::write(fd, data.data() + off, (off < half && !crash_point.empty() ? half : data.size()) - off);
    if (n < 0) {
      if (errno == EINTR) continue;
      int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      return Status::IoError("write to '{}' failed: {}", tmp, std::strerror(err));
    }
    off += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    return Status::IoError("fsync/close of '{}' failed: {}", tmp, std::strerror(errno));
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    ::unlink(tmp.c_str());
    return Status::IoError("rename '{}' -> '{}' failed: {}", tmp, path, std::strerror(errno));
  }
  // The rename is in the directory: without its fsync a power loss can leave
  // the old name (or none) even though the file's data are on disk.
  return SyncDirectoryOf(path);
}

Status SyncDirectoryOf(const std::string& path) {
  const size_t slash = path.rfind('/');
  const std::string dir = slash == std::string::npos ? "." : slash == 0 ? "/" : path.substr(0, slash);
  int fd = ::open(dir.c_str(), O_RDONLY | O_DIRECTORY);
  if (fd < 0) return Status::IoError("cannot open directory '{}' to sync it: {}", dir, std::strerror(errno));
  const int rc = ::fsync(fd);
  const int err = errno;
  ::close(fd);
  if (rc != 0) return Status::IoError("fsync of directory '{}' failed: {}", dir, std::strerror(err));
  return Status::Ok();
}

uint32_t Crc32(std::string_view data, uint32_t crc) {
  // ISA-L's reflected CRC-32 is zlib's crc32 (same polynomial, init and
  // chaining; tested against it) with carry-less multiply, and takes a 64-bit length.
  return crc32_gzip_refl(crc, reinterpret_cast<const unsigned char*>(data.data()), data.size());
}

Result<std::string> GzipDecompress(std::string_view data, const std::string& origin) {
  z_stream zs{};
  if (inflateInit2(&zs, 15 + 32) != Z_OK) return Status::Internal("inflateInit2 failed");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  std::string out;
  char buf[1 << 16];
  int rc;
  do {
    zs.next_out = reinterpret_cast<Bytef*>(buf);
    zs.avail_out = sizeof(buf);
    rc = inflate(&zs, Z_NO_FLUSH);
    if (rc != Z_OK && rc != Z_STREAM_END) {
      std::string msg = zs.msg ? zs.msg : (rc == Z_BUF_ERROR ? "unexpected end of data" : "zlib error");
      inflateEnd(&zs);
      return Status::Corruption("{}: gzip data is damaged after {} bytes ({})", origin, zs.total_in, msg);
    }
    out.append(buf, sizeof(buf) - zs.avail_out);
    if (rc != Z_STREAM_END && zs.avail_in == 0 && zs.avail_out != 0) {
      inflateEnd(&zs);
      return Status::Corruption("{}: gzip data is truncated ({} bytes read)", origin, data.size());
    }
  } while (rc != Z_STREAM_END);
  inflateEnd(&zs);
  return out;
}

Result<std::string> GzipCompress(std::string_view data, int level) {
  z_stream zs{};
  if (deflateInit2(&zs, level, Z_DEFLATED, 15 + 16, 8, Z_DEFAULT_STRATEGY) != Z_OK)
    return Status::Internal("deflateInit2 failed");
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data.data()));
  zs.avail_in = static_cast<uInt>(data.size());
  std::string out;
  char buf[1 << 16];
  int rc;
  do {
    zs.next_out = reinterpret_cast<Bytef*>(buf);
    zs.avail_out = sizeof(buf);
    rc = deflate(&zs, Z_FINISH);
    out.append(buf, sizeof(buf) - zs.avail_out);
  } while (rc == Z_OK);
  deflateEnd(&zs);
  if (rc != Z_STREAM_END) return Status::Internal("deflate failed ({})", rc);
  return out;
}

namespace {
bool EndsWithGz(const std::string& path) { return path.size() >= 3 && path.compare(path.size() - 3, 3, ".gz") == 0; }
}  // namespace

Result<std::string> ReadMaybeGzip(const std::string& path) {
  LAW_ASSIGN_OR_RETURN(std::string raw, ReadFile(path));
  if (!EndsWithGz(path)) return raw;
  return GzipDecompress(raw, path);
}

Status WriteMaybeGzipAtomic(const std::string& path, std::string_view data) {
  if (!EndsWithGz(path)) return WriteFileAtomic(path, data);
  LAW_ASSIGN_OR_RETURN(std::string z, GzipCompress(data));
  return WriteFileAtomic(path, z);
}

}  // namespace law::core
