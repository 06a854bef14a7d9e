#include "common/monitor/exporter_process.h"

#include <spawn.h>
#include <sys/wait.h>

#include <csignal>
#include <cstring>
#include <vector>

extern char** environ;

namespace law::monitor {

core::Result<std::unique_ptr<ExporterProcess>> ExporterProcess::Start(const std::string& exe, const std::string& file,
                                                                      const std::string& bind) {
  std::vector<std::string> args = {exe, "--file", file, "--bind", bind};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (int err = posix_spawn(&pid, exe.c_str(), nullptr, nullptr, argv.data(), environ); err != 0)
    return core::Status::Unavailable("cannot start {}: {}", exe, std::strerror(err));
  return std::unique_ptr<ExporterProcess>(new ExporterProcess(pid));
}

ExporterProcess::~ExporterProcess() {
  kill(pid_, SIGTERM);
  waitpid(pid_, nullptr, 0);
}

}  // namespace law::monitor
