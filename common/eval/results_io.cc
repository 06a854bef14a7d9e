#include <nlohmann/json.hpp>

#include <cmath>

#include "common/core/fileio.h"
#include "common/eval/evaluator.h"

namespace law::eval {

using json = nlohmann::json;

namespace {
json Finite(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }
}  // namespace

core::Status WriteResults(const std::string& path, const std::vector<EpisodeResult>& results,
                          const std::map<std::string, double>& extra) {
  json j;
  json summary = json::object();
  for (const auto& [k, v] : Summary(results)) summary[k] = Finite(v);
  for (const auto& [k, v] : extra) summary[k] = Finite(v);
  j["summary"] = summary;
  json eps = json::array();
  for (const auto& r : results) {
    json pos = json::array();
    for (const auto& p : r.positions) pos.push_back({p.x(), p.y(), p.z()});
    const auto& m = r.metrics;
    json e = {{"episode_id", r.episode_id},
              {"positions", pos},
              {"stopped", r.stopped},
              {"metrics",
               {{"tl", m.tl}, {"ne", Finite(m.ne)}, {"os", m.os}, {"success", m.success}, {"spl", m.spl},
                {"ndtw", m.ndtw}, {"sdtw", m.sdtw}, {"wa", m.wa}}}};
    if (!r.error.empty()) e["error"] = r.error;
    eps.push_back(e);
  }
  j["episodes"] = eps;
  return core::WriteFileAtomic(path, j.dump(1));
}

core::Result<std::vector<EpisodeResult>> ReadResults(const std::string& path) {
  LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(path));
  json j = json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.contains("episodes")) return core::Status::Corruption("{}: not a results.json", path);
  std::vector<EpisodeResult> out;
  try {
    for (const auto& e : j["episodes"]) {
      EpisodeResult r;
      r.episode_id = e.at("episode_id").get<std::string>();
      for (const auto& p : e.at("positions")) r.positions.emplace_back(p.at(0).get<float>(), p.at(1).get<float>(), p.at(2).get<float>());
      r.stopped = e.at("stopped").get<bool>();
      const auto& m = e.at("metrics");
      r.metrics.tl = m.at("tl").get<float>();
      r.metrics.ne = m.at("ne").is_null() ? INFINITY : m.at("ne").get<float>();
      r.metrics.os = m.at("os").get<bool>();
      r.metrics.success = m.at("success").get<bool>();
      r.metrics.spl = m.at("spl").get<float>();
      r.metrics.ndtw = m.at("ndtw").get<float>();
      r.metrics.sdtw = m.at("sdtw").get<float>();
      r.metrics.wa = m.at("wa").get<float>();
      if (e.contains("error")) r.error = e["error"].get<std::string>();
      out.push_back(std::move(r));
    }
  } catch (const json::exception& ex) {
    return core::Status::Corruption("{}: {}", path, ex.what());
  }
  return out;
}

}  // namespace law::eval
