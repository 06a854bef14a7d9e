// A Prometheus scrape endpoint (GET /metrics) for one process, through
// prometheus-cpp (whose headers stay in prometheus_exporter.cc), and
// `ExportMetrics`, which sets gauges from the same JSON object the process
// writes to its MetricsLog.
//
// Thread safety: every method may be called from any thread; scrapes are served
// by the exporter's own threads.
#pragma once

#include <map>
#include <memory>
#include <nlohmann/json_fwd.hpp>
#include <string>
#include <vector>

#include "common/core/status.h"

namespace law::monitor {

using Labels = std::map<std::string, std::string>;

class PrometheusExporter {
 public:
  // Listens on `bind`, "HOST:PORT" ("127.0.0.1:9464", "0.0.0.0:9464"; port 0
  // picks a free one, see port()). An address that cannot be bound (in use, bad
  // host) is an Unavailable error naming it.
  static core::Result<std::unique_ptr<PrometheusExporter>> Start(const std::string& bind);
  // Stops serving; takes up to 2 s (civetweb polls its listening socket every 2 s).
  ~PrometheusExporter();
  PrometheusExporter(const PrometheusExporter&) = delete;
  PrometheusExporter& operator=(const PrometheusExporter&) = delete;

  // The port it listens on.
  int port() const;

  // Metric names must start with "law_" and be valid Prometheus names, label
  // names valid label names; otherwise, or when `name` was first used as the
  // other kind of metric, InvalidArgument naming it. A name's help text is the
  // one given when it was first used.
  core::Status SetGauge(const std::string& name, const std::string& help, const Labels& labels, double value);
  // Counters only go up: SetCounter raises the series to `total` (a running
  // total the process keeps, e.g. trajectories stored) and is an error when
  // `total` is below the value exported so far; IncrementCounter adds `by` >= 0.
  core::Status SetCounter(const std::string& name, const std::string& help, const Labels& labels, double total);
  core::Status IncrementCounter(const std::string& name, const std::string& help, const Labels& labels, double by = 1);

 private:
  struct Impl;
  explicit PrometheusExporter(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

// One gauge value that `FlattenMetrics` derived from a metrics object.
struct GaugeSample {
  std::string name;
  Labels labels;
  double value = 0;
  bool operator==(const GaugeSample&) const = default;
};

// The gauges of a metrics object (docs/ARCHITECTURE.md, "Metrics"):
//   a top-level number or bool "KEY": v          -> law_KEY v   ("t" is skipped:
//                                                   Prometheus stamps its own time)
//   an object of objects "KEYs": {"ID": {"F": v}} -> law_KEY_F{KEY="ID"} v
//                                                   ("actors" -> law_actor_F{actor="3"})
// Strings, nulls, arrays and other shapes are skipped. Characters a Prometheus
// name cannot hold become '_'. Sorted by name, then labels.
std::vector<GaugeSample> FlattenMetrics(const nlohmann::json& metrics);

// Sets every gauge of FlattenMetrics(metrics) (help text "see docs/ARCHITECTURE.md, Metrics").
core::Status ExportMetrics(PrometheusExporter& exporter, const nlohmann::json& metrics);

}  // namespace law::monitor
