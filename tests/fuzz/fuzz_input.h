// The fuzz inputs as files, for readers that take a path: a memory file (no disk,
// no cleanup) and a scratch directory for readers that look beside their file.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace law::fuzz {

// A memfd holding the last bytes written; path() opens it afresh (/proc/self/fd/N),
// so a reader sees an ordinary file of exactly those bytes. One per process.
class MemoryFile {
 public:
  explicit MemoryFile(const char* name);
  // Replaces the contents; returns path().
  const std::string& Write(std::string_view bytes);
  const std::string& path() const { return path_; }

 private:
  int fd_ = -1;
  std::string path_;
};

// A directory of this process, in /dev/shm when it exists (removed at exit).
const std::string& ScratchDir();
// Writes `bytes` to `path` (replacing it) or aborts: a harness failure, not a finding.
void WriteFileOrDie(const std::string& path, std::string_view bytes);

// The project's logs (LAW_LOG_LEVEL=off unless set) and protobuf's (its "invalid UTF-8"
// line for a proto3 string) off: one line per input would cost more than the input.
void QuietLogs();

inline std::string_view AsView(const uint8_t* data, size_t size) {
  return std::string_view(reinterpret_cast<const char*>(data), size);
}

}  // namespace law::fuzz
