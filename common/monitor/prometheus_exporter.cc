#include "common/monitor/prometheus_exporter.h"

#include <prometheus/check_names.h>
#include <prometheus/counter.h>
#include <prometheus/exposer.h>
#include <prometheus/gauge.h>
#include <prometheus/registry.h>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <mutex>
#include <nlohmann/json.hpp>
#include <tuple>
#include <variant>

namespace law::monitor {

using core::Status;

struct PrometheusExporter::Impl {
  // Constant after Start.
  std::string bind;
  std::shared_ptr<prometheus::Registry> registry = std::make_shared<prometheus::Registry>();
  std::unique_ptr<prometheus::Exposer> exposer;

  // State below is protected by mu (the families themselves are thread-safe; the
  // lock makes a counter's read-then-raise one step and guards the map).
  std::mutex mu;
  std::map<std::string, std::variant<prometheus::Family<prometheus::Gauge>*, prometheus::Family<prometheus::Counter>*>>
      families;

  Status CheckNames(const std::string& name, const Labels& labels) const {
    if (name.rfind("law_", 0) != 0 || !prometheus::CheckMetricName(name))
      return Status::InvalidArgument("metric name '{}' is not a valid Prometheus name starting with law_", name);
    for (const auto& [key, value] : labels)
      if (!prometheus::CheckLabelName(key))
        return Status::InvalidArgument("metric '{}': label name '{}' is not a valid Prometheus label", name, key);
    return Status::Ok();
  }

  // The family of `name` as a T, registered on first use. Requires mu.
  template <typename T>
  core::Result<prometheus::Family<T>*> FamilyOf(const std::string& name, const std::string& help,
                                                const Labels& labels) {
    LAW_RETURN_IF_ERROR(CheckNames(name, labels));
    auto it = families.find(name);
    if (it == families.end()) {
      prometheus::Family<T>* family = nullptr;
      if constexpr (std::is_same_v<T, prometheus::Gauge>)
        family = &prometheus::BuildGauge().Name(name).Help(help).Register(*registry);
      else
        family = &prometheus::BuildCounter().Name(name).Help(help).Register(*registry);
      it = families.emplace(name, family).first;
    }
    auto* family = std::get_if<prometheus::Family<T>*>(&it->second);
    if (!family)
      return Status::InvalidArgument("metric '{}' is already a {}", name,
                                     std::is_same_v<T, prometheus::Gauge> ? "counter" : "gauge");
    return *family;
  }
};

core::Result<std::unique_ptr<PrometheusExporter>> PrometheusExporter::Start(const std::string& bind) {
  auto impl = std::make_unique<Impl>();
  impl->bind = bind;
  try {
    impl->exposer = std::make_unique<prometheus::Exposer>(bind, /*num_threads=*/1);
  } catch (const std::exception& e) {
    return Status::Unavailable("cannot serve Prometheus metrics on '{}' (address in use or not valid): {}", bind,
                               e.what());
  }
  impl->exposer->RegisterCollectable(impl->registry);
  return std::unique_ptr<PrometheusExporter>(new PrometheusExporter(std::move(impl)));
}

PrometheusExporter::PrometheusExporter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
PrometheusExporter::~PrometheusExporter() = default;

int PrometheusExporter::port() const {
  const auto ports = impl_->exposer->GetListeningPorts();
  return ports.empty() ? 0 : ports.front();
}

Status PrometheusExporter::SetGauge(const std::string& name, const std::string& help, const Labels& labels,
                                    double value) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  LAW_ASSIGN_OR_RETURN(auto* family, impl_->FamilyOf<prometheus::Gauge>(name, help, labels));
  family->Add(labels).Set(value);
  return Status::Ok();
}

Status PrometheusExporter::SetCounter(const std::string& name, const std::string& help, const Labels& labels,
                                      double total) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  LAW_ASSIGN_OR_RETURN(auto* family, impl_->FamilyOf<prometheus::Counter>(name, help, labels));
  auto& counter = family->Add(labels);
  if (!(total >= counter.Value()))
    return Status::InvalidArgument("counter '{}' cannot go from {} down to {}", name, counter.Value(), total);
  counter.Increment(total - counter.Value());
  return Status::Ok();
}

Status PrometheusExporter::IncrementCounter(const std::string& name, const std::string& help, const Labels& labels,
                                            double by) {
  if (!(by >= 0)) return Status::InvalidArgument("counter '{}': increment {} is negative", name, by);
  std::lock_guard<std::mutex> lock(impl_->mu);
  LAW_ASSIGN_OR_RETURN(auto* family, impl_->FamilyOf<prometheus::Counter>(name, help, labels));
  family->Add(labels).Increment(by);
  return Status::Ok();
}

namespace {

// `key` with every character a Prometheus name cannot hold replaced by '_'.
std::string NamePart(const std::string& key) {
  std::string s = key;
  for (char& c : s)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '_') c = '_';
  return s;
}

// A JSON number or bool as a gauge value.
bool GaugeValue(const nlohmann::json& v, double* out) {
  if (v.is_boolean())
    *out = v.get<bool>() ? 1 : 0;
  else if (v.is_number())
    *out = v.get<double>();
  else
    return false;
  return true;
}

}  // namespace

std::vector<GaugeSample> FlattenMetrics(const nlohmann::json& metrics) {
  std::vector<GaugeSample> out;
  if (!metrics.is_object()) return out;
  double value = 0;
  for (const auto& [key, v] : metrics.items()) {
    if (key == "t") continue;
    if (GaugeValue(v, &value)) {
      out.push_back({"law_" + NamePart(key), {}, value});
      continue;
    }
    if (!v.is_object()) continue;
    // "actors" -> the label "actor" and the prefix law_actor_.
    std::string label = NamePart(key);
    if (label.size() > 1 && label.back() == 's') label.pop_back();
    for (const auto& [id, fields] : v.items()) {
      if (!fields.is_object()) continue;
      for (const auto& [field, fv] : fields.items())
        if (GaugeValue(fv, &value)) out.push_back({"law_" + label + "_" + NamePart(field), {{label, id}}, value});
    }
  }
  std::sort(out.begin(), out.end(), [](const GaugeSample& a, const GaugeSample& b) {
    return std::tie(a.name, a.labels) < std::tie(b.name, b.labels);
  });
  return out;
}

Status ExportMetrics(PrometheusExporter& exporter, const nlohmann::json& metrics) {
  for (const auto& g : FlattenMetrics(metrics))
    LAW_RETURN_IF_ERROR(exporter.SetGauge(g.name, "see docs/ARCHITECTURE.md, Metrics", g.labels, g.value));
  return Status::Ok();
}

}  // namespace law::monitor
