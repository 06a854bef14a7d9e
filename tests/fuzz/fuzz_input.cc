#include "tests/fuzz/fuzz_input.h"

#include <fcntl.h>
#include <google/protobuf/stubs/logging.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <filesystem>

namespace law::fuzz {

MemoryFile::MemoryFile(const char* name) {
  fd_ = ::memfd_create(name, 0);
  if (fd_ < 0) {
    std::perror("memfd_create");
    std::abort();
  }
  path_ = "/proc/self/fd/" + std::to_string(fd_);
}

const std::string& MemoryFile::Write(std::string_view bytes) {
  if (::ftruncate(fd_, 0) != 0 ||
      (!bytes.empty() && ::pwrite(fd_, bytes.data(), bytes.size(), 0) != static_cast<ssize_t>(bytes.size()))) {
    std::perror("memfd write");
    std::abort();
  }
  return path_;
}

const std::string& ScratchDir() {
  static const std::string dir = [] {
    namespace fs = std::filesystem;
    const fs::path base = fs::is_directory("/dev/shm") ? fs::path("/dev/shm") : fs::temp_directory_path();
    std::string d = (base / ("law_fuzz_" + std::to_string(::getpid()))).string();
    fs::create_directories(d);
    static const std::string to_remove = d;
    std::atexit([] {
      std::error_code ec;
      fs::remove_all(to_remove, ec);
    });
    return d;
  }();
  return dir;
}

void QuietLogs() {
  ::setenv("LAW_LOG_LEVEL", "off", /*overwrite=*/0);
  google::protobuf::SetLogHandler(nullptr);
}

void WriteFileOrDie(const std::string& path, std::string_view bytes) {
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f || std::fwrite(bytes.data(), 1, bytes.size(), f) != bytes.size() || std::fclose(f) != 0) {
    std::perror(path.c_str());
    std::abort();
  }
}

}  // namespace law::fuzz
