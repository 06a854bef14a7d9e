// exporter_fixture JSON SECONDS: serves the gauges of one metrics object
// (monitor::ExportMetrics) on 127.0.0.1 at a free port, prints "port N", and
// exits after SECONDS. For prometheus_scrape_test.sh.
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <nlohmann/json.hpp>
#include <thread>

#include "common/monitor/prometheus_exporter.h"

int main(int argc, char** argv) {
  if (argc != 3) {
    std::fprintf(stderr, "usage: exporter_fixture JSON SECONDS\n");
    return 2;
  }
  const auto metrics = nlohmann::json::parse(argv[1], nullptr, /*allow_exceptions=*/false);
  if (!metrics.is_object()) {
    std::fprintf(stderr, "error: '%s' is not a JSON object\n", argv[1]);
    return 1;
  }
  auto exporter = law::monitor::PrometheusExporter::Start("127.0.0.1:0");
  if (!exporter.ok()) {
    std::fprintf(stderr, "error: %s\n", exporter.status().ToString().c_str());
    return 1;
  }
  if (auto s = law::monitor::ExportMetrics(**exporter, metrics); !s.ok()) {
    std::fprintf(stderr, "error: %s\n", s.ToString().c_str());
    return 1;
  }
  std::printf("port %d\n", (*exporter)->port());
  std::fflush(stdout);
  std::this_thread::sleep_for(std::chrono::seconds(std::atoi(argv[2])));
  return 0;
}
