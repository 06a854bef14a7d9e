#include "common/monitor/metrics_log.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/core/clock.h"
#include "common/core/fileio.h"
#include "common/core/log.h"

namespace law::monitor {

using core::Status;

double ResidentMemoryMb() {
  std::ifstream in("/proc/self/status");
  std::string line;
  while (std::getline(in, line)) {
    long kb = 0;
    if (std::sscanf(line.c_str(), "VmRSS: %ld kB", &kb) == 1) return static_cast<double>(kb) / 1024.0;
  }
  return NAN;
}

namespace {

Status WriteAll(int fd, const std::string& data, const std::string& path) {
  size_t off = 0;
  while (off < data.size()) {
    ssize_t n = ::write(fd, data.data() + off, data.size() - off);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return Status::IoError("write to '{}' failed: {}", path, std::strerror(errno));
    off += static_cast<size_t>(n);
  }
  return Status::Ok();
}

// Cuts a last line that lacks its '\n' (a process killed mid-write), so the
// next line does not join it.
Status CutTornTail(int fd, const std::string& path) {
  struct stat st;
  if (::fstat(fd, &st) != 0) return Status::IoError("stat of '{}' failed: {}", path, std::strerror(errno));
  off_t end = st.st_size, keep = 0;
  char buf[4096];
  for (off_t pos = end; pos > 0 && keep == 0;) {
    const off_t start = std::max<off_t>(0, pos - static_cast<off_t>(sizeof(buf)));
    const ssize_t n = ::pread(fd, buf, static_cast<size_t>(pos - start), start);
    if (n != pos - start) return Status::IoError("read of '{}' failed: {}", path, std::strerror(errno));
    for (ssize_t i = n - 1; i >= 0; --i)
      if (buf[i] == '\n') {
        keep = start + i + 1;
        break;
      }
    pos = start;
  }
  if (keep == end) return Status::Ok();
  if (::ftruncate(fd, keep) != 0)
    return Status::IoError("cannot cut the torn last line of '{}': {}", path, std::strerror(errno));
  core::Logger("monitor")->warn("{}: cut a torn last line ({} bytes)", path, end - keep);
  return Status::Ok();
}

}  // namespace

struct MetricsLog::Impl {
  // Constant after Start.
  std::string path;
  Sampler sampler;
  std::chrono::milliseconds period;
  int fd = -1;

  std::thread thread;
  std::atomic<int> lines{0};
  bool stopped = false;  // owner's thread only
  Status final_status;   // owner's thread only, set by Stop

  // State below is protected by mu.
  std::mutex mu;
  std::condition_variable cv;
  bool stop = false;
  Status first_error;

  void Record(const Status& s) {
    std::lock_guard<std::mutex> lock(mu);
    if (!first_error.ok()) return;
    first_error = s;
    core::Logger("monitor")->error("{}", s.ToString());
  }

  void WriteLine() {
    nlohmann::json j;
    try {
      j = sampler();
    } catch (const std::exception& e) {
      return Record(Status::Internal("{}: the metrics sampler threw: {}", path, e.what()));
    }
    if (!j.is_object())
      return Record(Status::InvalidArgument("{}: the metrics sampler returned {}, not an object", path, j.type_name()));
    j["t"] = core::UnixSeconds();
    j["rss_mb"] = ResidentMemoryMb();
    const std::string line = j.dump(-1, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
    // A line that fails half-way (a full disk) is taken back, so the file
    // never holds a broken line before good ones.
    const off_t start = ::lseek(fd, 0, SEEK_END);
    Status s = WriteAll(fd, line, path);
    if (!s.ok()) {
      if (start >= 0 && ::ftruncate(fd, start) != 0) s = s.WithContext("and cutting the partial line failed");
      return Record(s);
    }
    ++lines;
  }

  void Run() {
    auto next = std::chrono::steady_clock::now() + period;
    std::unique_lock<std::mutex> lock(mu);
    while (!cv.wait_until(lock, next, [this] { return stop; })) {
      lock.unlock();
      WriteLine();
      lock.lock();
      next += period;
      const auto now = std::chrono::steady_clock::now();
      if (next < now) next = now + period;  // after a stall, no burst of catch-up lines
    }
    lock.unlock();
    WriteLine();  // the final line
  }
};

core::Result<std::unique_ptr<MetricsLog>> MetricsLog::Start(const std::string& path, Sampler sampler,
                                                            std::chrono::milliseconds period) {
  if (!sampler) return Status::InvalidArgument("{}: no metrics sampler", path);
  if (period.count() <= 0)
    return Status::InvalidArgument("{}: metrics period {} ms is not positive", path, period.count());
  const auto parent = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  if (ec) return Status::IoError("cannot create the metrics directory '{}': {}", parent.string(), ec.message());
  const int fd = ::open(path.c_str(), O_RDWR | O_CREAT | O_APPEND | O_CLOEXEC, 0644);
  if (fd < 0) return Status::IoError("cannot open the metrics log '{}': {}", path, std::strerror(errno));
  if (Status s = CutTornTail(fd, path); !s.ok()) {
    ::close(fd);
    return s;
  }
  auto impl = std::make_unique<Impl>();
  impl->path = path;
  impl->sampler = std::move(sampler);
  impl->period = period;
  impl->fd = fd;
  Impl* raw = impl.get();
  impl->thread = std::thread([raw] { raw->Run(); });
  return std::unique_ptr<MetricsLog>(new MetricsLog(std::move(impl)));
}

MetricsLog::MetricsLog(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

MetricsLog::~MetricsLog() { (void)Stop(); }

Status MetricsLog::Stop() {
  if (impl_->stopped) return impl_->final_status;
  {
    std::lock_guard<std::mutex> lock(impl_->mu);
    impl_->stop = true;
  }
  impl_->cv.notify_all();
  impl_->thread.join();
  impl_->stopped = true;
  if (::close(impl_->fd) != 0)
    impl_->Record(Status::IoError("close of '{}' failed: {}", impl_->path, std::strerror(errno)));
  std::lock_guard<std::mutex> lock(impl_->mu);
  impl_->final_status = impl_->first_error;
  return impl_->final_status;
}

int MetricsLog::lines_written() const { return impl_->lines.load(); }

core::Result<std::vector<nlohmann::json>> ReadJsonLines(const std::string& path, bool* skipped_tail) {
  if (skipped_tail) *skipped_tail = false;
  LAW_ASSIGN_OR_RETURN(std::string text, core::ReadMaybeGzip(path));
  std::vector<nlohmann::json> out;
  size_t pos = 0;
  for (int number = 1; pos < text.size(); ++number) {
    size_t end = text.find('\n', pos);
    const bool terminated = end != std::string::npos;
    if (!terminated) end = text.size();
    const std::string_view line(text.data() + pos, end - pos);
    pos = end + 1;
    if (line.find_first_not_of(" \t\r") == std::string_view::npos) continue;
    nlohmann::json j = nlohmann::json::parse(line, nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded() && !terminated) {
      if (skipped_tail) *skipped_tail = true;
      break;
    }
    if (j.is_discarded()) return Status::Corruption("{}:{}: not valid JSON: {:.60}", path, number, line);
    if (!j.is_object()) return Status::Corruption("{}:{}: a {}, not a JSON object", path, number, j.type_name());
    out.push_back(std::move(j));
  }
  return out;
}

}  // namespace law::monitor
