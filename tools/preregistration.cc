#include "tools/preregistration.h"

#include <algorithm>
#include <set>
#include <sstream>

#include "tools/json_fields.h"

namespace law::tools::experiment {
namespace {

using core::Result;
using core::Status;
using json = nlohmann::json;

Result<std::vector<std::string>> StringList(const json& obj, const At& at, const std::string& key) {
  LAW_ASSIGN_OR_RETURN(const json* a, GetArray(obj, at, key, true));
  std::vector<std::string> out;
  for (size_t i = 0; i < a->size(); ++i) {
    if (!(*a)[i].is_string()) return WrongType(at.Field(key).Index(i), "a string", (*a)[i]);
    out.push_back((*a)[i].get<std::string>());
  }
  return out;
}

Result<const json*> Object(const json& obj, const At& at, const std::string& key) {
  LAW_ASSIGN_OR_RETURN(const json* v, Get(obj, at, key, true));
  if (!v->is_object()) return WrongType(at.Field(key), "an object", *v);
  return v;
}

}  // namespace

std::string Preregistration::PartOf(const std::string& dataset, const std::string& supervision) {
  if (dataset != "benchmark") return dataset;  // r2r-like
  if (supervision == "goal" || supervision == "law-pano") return "main";
  return "ablation";
}

bool Preregistration::Registers(const std::string& dataset, const std::string& supervision, int seed) const {
  auto it = seeds.find(PartOf(dataset, supervision));
  return it != seeds.end() && std::count(it->second.begin(), it->second.end(), seed) > 0;
}

std::vector<std::string> ConfigSettings(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    const size_t first = line.find_first_not_of(" \t\r");
    if (first == std::string::npos || line[first] == '#') continue;
    out.push_back(line);
  }
  return out;
}

Result<Preregistration> LoadPreregistration(const std::string& path) {
  LAW_ASSIGN_OR_RETURN(json j, ParseJsonFile(path, ""));
  const At at{path, ""};
  Preregistration p;
  p.path = path;
  LAW_ASSIGN_OR_RETURN(p.experiment, GetString(j, at, "experiment", true));
  LAW_ASSIGN_OR_RETURN(p.registered, GetString(j, at, "registered", true));
  LAW_ASSIGN_OR_RETURN(p.commit, GetString(j, at, "commit", true));
  LAW_ASSIGN_OR_RETURN(p.preset, GetString(j, at, "preset", true));
  LAW_ASSIGN_OR_RETURN(p.config, GetString(j, at, "config", true));
  LAW_ASSIGN_OR_RETURN(p.config_settings, StringList(j, at, "config_settings"));
  if (p.config_settings.empty()) return Status::InvalidArgument("{}: config_settings: empty", path);
  LAW_ASSIGN_OR_RETURN(const json* seeds, Object(j, at, "seeds"));
  for (const auto& [part, list] : seeds->items()) {
    const At sa = at.Field("seeds").Field(part);
    if (part != "main" && part != "ablation" && part != "r2r-like")
      return Status::InvalidArgument("{}: seeds: unknown part '{}' (main, ablation, r2r-like)", path, part);
    if (!list.is_array() || list.empty()) return WrongType(sa, "a non-empty array of seeds", list);
    std::set<int64_t> seen;
    for (size_t i = 0; i < list.size(); ++i) {
      if (!list[i].is_number_integer() || list[i].get<int64_t>() < 1 || list[i].get<int64_t>() > 1000000)
        return WrongType(sa.Index(i), "a seed from 1 to 1000000", list[i]);
      if (!seen.insert(list[i].get<int64_t>()).second)
        return Status::InvalidArgument("{}: {}: seed {} twice", path, sa.path, list[i].get<int64_t>());
      p.seeds[part].push_back(static_cast<int>(list[i].get<int64_t>()));
    }
  }
  if (!p.seeds.count("main")) return Status::InvalidArgument("{}: seeds: no 'main' part", path);
  LAW_ASSIGN_OR_RETURN(const json* test, Object(j, at, "test_split"));
  const At ta = at.Field("test_split");
  LAW_ASSIGN_OR_RETURN(p.test.dataset, GetString(*test, ta, "dataset", true));
  LAW_ASSIGN_OR_RETURN(int64_t houses, GetInt(*test, ta, "houses", true));
  LAW_ASSIGN_OR_RETURN(int64_t per_house, GetInt(*test, ta, "episodes_per_house", true));
  LAW_ASSIGN_OR_RETURN(int64_t test_seed, GetInt(*test, ta, "test_seed", true));
  if (houses < 1 || houses > 1000 || per_house < 1 || per_house > 100000 || test_seed < 0)
    return Status::InvalidArgument(
        "{}: test_split: {} houses of {} episodes, test seed {} (1-1000 houses, >= 1 "
        "episode, seed >= 0)",
        path, houses, per_house, test_seed);
  p.test.houses = static_cast<int>(houses);
  p.test.episodes_per_house = static_cast<int>(per_house);
  p.test.seed = static_cast<uint64_t>(test_seed);
  LAW_ASSIGN_OR_RETURN(const json* sel, Object(j, at, "selection"));
  LAW_ASSIGN_OR_RETURN(p.selection.split, GetString(*sel, at.Field("selection"), "split", true));
  LAW_ASSIGN_OR_RETURN(int64_t sel_n, GetInt(*sel, at.Field("selection"), "episodes", true));
  if (p.selection.split == "test" || sel_n < 1)
    return Status::InvalidArgument(
        "{}: selection: checkpoints are chosen on {} episodes of '{}' (not the test split, "
        "at least 1)",
        path, sel_n, p.selection.split);
  p.selection.episodes = static_cast<int>(sel_n);
  LAW_ASSIGN_OR_RETURN(const json* an, Object(j, at, "analysis"));
  const At aa = at.Field("analysis");
  LAW_ASSIGN_OR_RETURN(p.a, GetString(*an, aa, "a", true));
  LAW_ASSIGN_OR_RETURN(p.b, GetString(*an, aa, "b", true));
  LAW_ASSIGN_OR_RETURN(p.primary_metrics, StringList(*an, aa, "primary_metrics"));
  if (p.primary_metrics.empty()) return Status::InvalidArgument("{}: analysis.primary_metrics: empty", path);
  for (const auto& m : p.primary_metrics)
    if (m != "success" && m != "ndtw" && m != "waypoint_accuracy" && m != "spl" && m != "sdtw")
      return Status::InvalidArgument(
          "{}: analysis.primary_metrics: unknown metric '{}' (success, spl, ndtw, sdtw, "
          "waypoint_accuracy)",
          path, m);
  LAW_ASSIGN_OR_RETURN(p.alpha, GetNumber(*an, aa, "alpha", true));
  if (!(p.alpha > 0 && p.alpha < 1))
    return Status::InvalidArgument("{}: analysis.alpha {} is not in (0, 1)", path, p.alpha);
  LAW_ASSIGN_OR_RETURN(int64_t resamples, GetInt(*an, aa, "resamples", true));
  LAW_ASSIGN_OR_RETURN(int64_t bseed, GetInt(*an, aa, "bootstrap_seed", true));
  if (resamples < 100 || resamples > 1000000 || bseed < 0)
    return Status::InvalidArgument("{}: analysis: {} resamples (100-1000000), seed {}", path, resamples, bseed);
  p.resamples = static_cast<int>(resamples);
  p.bootstrap_seed = static_cast<uint64_t>(bseed);
  LAW_ASSIGN_OR_RETURN(const json* power, Object(j, at, "power"));
  LAW_ASSIGN_OR_RETURN(p.power_sr_difference, GetNumber(*power, at.Field("power"), "sr_difference", true));
  return p;
}

std::vector<std::string> DifferencesFrom(const Preregistration& p, const CallOfExperiment& call) {
  std::vector<std::string> out;
  if (call.preset != p.preset) out.push_back(fmt::format("preset '{}', registered '{}'", call.preset, p.preset));
  const std::vector<std::string> settings = ConfigSettings(call.config_text);
  if (settings != p.config_settings) {
    size_t i = 0;
    while (i < settings.size() && i < p.config_settings.size() && settings[i] == p.config_settings[i]) ++i;
    out.push_back(fmt::format("config setting {}: '{}', registered '{}'", i + 1,
                              i < settings.size() ? settings[i] : "(none)",
                              i < p.config_settings.size() ? p.config_settings[i] : "(none)"));
  }
  for (const auto& r : call.runs)
    if (!p.Registers(r.dataset, r.supervision, r.seed))
      out.push_back(fmt::format("run {}/{}/seed{} is not registered", r.dataset, r.supervision, r.seed));
  return out;
}

}  // namespace law::tools::experiment
