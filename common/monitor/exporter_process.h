// law-metrics-exporter as a child process: it serves the newest line of a
// JSON-lines metrics file as Prometheus gauges (see learner/
// metrics_exporter_main.cc for why the learner does not serve it itself). The
// child is stopped (SIGTERM, then waited for) when this object is destroyed,
// and it exits by itself if its parent dies.
#pragma once

#include <sys/types.h>

#include <memory>
#include <string>

#include "common/core/status.h"

namespace law::monitor {

class ExporterProcess {
 public:
  // Starts `exe` --file FILE --bind BIND.
  static core::Result<std::unique_ptr<ExporterProcess>> Start(const std::string& exe, const std::string& file,
                                                              const std::string& bind);
  ~ExporterProcess();
  ExporterProcess(const ExporterProcess&) = delete;
  ExporterProcess& operator=(const ExporterProcess&) = delete;
  pid_t pid() const { return pid_; }

 private:
  explicit ExporterProcess(pid_t pid) : pid_(pid) {}
  pid_t pid_;
};

}  // namespace law::monitor
