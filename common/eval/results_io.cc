#include <cmath>
#include <nlohmann/json.hpp>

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
  for (const auto& [k, v] : Summarize(results).ToMap()) summary[k] = Finite(v);
  for (const auto& [k, v] : extra) summary[k] = Finite(v);
  j["summary"] = summary;
  json eps = json::array();
  for (const auto& r : results) {
    json pos = json::array();
    for (const auto& p : r.positions) pos.push_back({p.x(), p.y(), p.z()});
    const auto& m = r.metrics;
    json e = {{"episode_id", r.episode_id},
              {"positions", pos},
              {"actions", r.actions},
              {"stopped", r.stopped},
              {"metrics",
               {{"tl", m.tl},
                {"ne", Finite(m.ne)},
                {"os", m.os},
                {"success", m.success},
                {"spl", m.spl},
                {"ndtw", m.ndtw},
                {"sdtw", m.sdtw},
                {"wa", m.wa},
                {"route_distance", Finite(m.route_distance)},
                {"route_progress", Finite(m.route_progress)}}}};
    if (!r.status.ok()) e["error"] = r.status.ToString();
    eps.push_back(e);
  }
  j["episodes"] = eps;
  return core::WriteFileAtomic(path, j.dump(1));
}

}  // namespace law::eval
