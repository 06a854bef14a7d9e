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
#include <csignal>
#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/core/process.h"
#include "common/monitor/prometheus_exporter.h"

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
    std::ifstream in(file);
    std::string line, last;
    while (std::getline(in, line))
      if (!line.empty()) last = line;
    auto j = nlohmann::json::parse(last, nullptr, false);
    if (j.is_object()) (void)law::monitor::ExportMetrics(**exporter, j);
    std::this_thread::sleep_for(std::chrono::seconds(1));
  }
  return 0;
}
