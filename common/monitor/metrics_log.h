// A process's metrics as JSON lines: `MetricsLog` appends one object per period
// (RUN/metrics/learner.jsonl, RUN/metrics/actor-<id>.jsonl; schema in
// docs/ARCHITECTURE.md, "Metrics"), `ReadJsonLines` reads such a file back.
//
// File contract: UTF-8, one JSON object per line, each line written with one
// write(2) and ended by '\n'. A process killed mid-write can leave a last line
// without its '\n': `MetricsLog::Start` cuts it before appending, and
// `ReadJsonLines` skips it when it does not parse (a file being written).
#pragma once

#include <chrono>
#include <functional>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "common/core/status.h"

namespace law::monitor {

// The resident set size of this process in MiB (VmRSS of /proc/self/status), NaN if unknown.
double ResidentMemoryMb();

class MetricsLog {
 public:
  // Returns the process's metrics as a JSON object. Called on the log's thread,
  // so it must read the process's state safely (atomics, or its own lock).
  using Sampler = std::function<nlohmann::json()>;

  // Opens `path` for appending (creating its parent directories; a resumed
  // process continues the file) and starts a thread that, every `period`, calls
  // `sampler`, adds "t" (unix time in seconds, fractional) and "rss_mb", and
  // appends the line. Errors (directory, open, cut of a torn tail) name the path.
  static core::Result<std::unique_ptr<MetricsLog>> Start(const std::string& path, Sampler sampler,
                                                         std::chrono::milliseconds period = std::chrono::seconds(1));
  // Stop()s if the owner did not.
  ~MetricsLog();
  MetricsLog(const MetricsLog&) = delete;
  MetricsLog& operator=(const MetricsLog&) = delete;

  // Writes a final line, joins the thread and closes the file. Returns the first
  // error the log met (a failed write, a sampler that threw or returned a
  // non-object; the line is skipped, the log goes on). The first error is also
  // logged when it happens, later ones are not. Idempotent: later calls return
  // the same Status. Call from the owner's thread.
  core::Status Stop();

  // Lines written so far. Thread-safe.
  int lines_written() const;

 private:
  struct Impl;
  explicit MetricsLog(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// Every line of a JSON-lines file, each an object. A line that is not a JSON
// object is a Corruption error naming `path:line`; blank lines are skipped; a
// last line without '\n' that does not parse is a write in progress (or torn)
// and is skipped, reported through `skipped_tail` when given.
core::Result<std::vector<nlohmann::json>> ReadJsonLines(const std::string& path, bool* skipped_tail = nullptr);

}  // namespace law::monitor
