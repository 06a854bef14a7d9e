// law-metrics-exporter: serves the newest line of a JSON-lines metrics file
// (the learner's RUN/metrics/learner.jsonl) as Prometheus gauges on HOST:PORT,
// re-read every second. law-learner --metrics-port starts it as a child
// process: civetweb (under prometheus-cpp) fails to start inside a process that
// links Debian's LibTorch 1.13 ("null context when constructing CivetServer"
// after a successful bind; reproduced with a five-line program linked with
// -ltorch_cpu), so the endpoint lives beside the learner, not in it. It exits
// when its parent does.
#include <sys/prctl.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <csignal>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/core/process.h"
#include "common/monitor/prometheus_exporter.h"

namespace {

// The newest complete line of `path`, read from its tail only (the file grows
// by a line a second for the whole run).
std::string LastLine(const std::string& path) {
  std::ifstream in(path, std::ios::binary | std::ios::ate);
  if (!in) return "";
  const std::streamoff size = in.tellg();
  const std::streamoff from = std::max<std::streamoff>(0, size - (64 << 10));
  std::string tail(static_cast<size_t>(size - from), '\0');
  in.seekg(from);
  in.read(tail.data(), static_cast<std::streamsize>(tail.size()));
  const size_t end = tail.rfind('\n');  // where the last complete line ends
  if (end == std::string::npos) return "";
  const size_t prev = end == 0 ? std::string::npos : tail.rfind('\n', end - 1);
  const size_t begin = prev == std::string::npos ? 0 : prev + 1;
  return tail.substr(begin, end - begin);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"law-metrics-exporter: a JSON-lines metrics file as a Prometheus endpoint"};
  std::string file, bind;
  app.add_option("--file", file, "metrics file (JSON lines; the newest line is served)")->required();
  app.add_option("--bind", bind, "HOST:PORT to serve /metrics on")->required();
  CLI11_PARSE(app, argc, argv);
  prctl(PR_SET_PDEATHSIG, SIGTERM);  // never outlive the learner
  const pid_t parent = getppid();
  law::core::InstallStopSignals();
  auto exporter = law::monitor::PrometheusExporter::Start(bind);
  if (!exporter.ok()) {
    std::fprintf(stderr, "law-metrics-exporter: %s\n", exporter.status().ToString().c_str());
    return 1;
  }
  std::fprintf(stderr, "law-metrics-exporter: serving %s on http://%s/metrics\n", file.c_str(), bind.c_str());
  while (!law::core::StopRequested() && getppid() == parent) {
    auto j = nlohmann::json::parse(LastLine(file), nullptr, false);
    if (j.is_object()) (void)law::monitor::ExportMetrics(**exporter, j);
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  return 0;
}
