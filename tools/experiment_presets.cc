#include "tools/experiment_presets.h"

#include <yaml-cpp/yaml.h>

#include <regex>
#include <set>

#include "common/core/fileio.h"

namespace law::tools::experiment {

using core::Result;
using core::Status;

namespace {

// Single-quoted for bash.
std::string Quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) out += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return out + "'";
}

std::string Array(const std::vector<std::string>& v) {
  std::string out = "(";
  for (size_t i = 0; i < v.size(); ++i) out += (i ? " " : "") + Quote(v[i]);
  return out + ")";
}

// The fields of a mapping, each looked at once; whatever is left is unknown.
class Fields {
 public:
  Fields(const YAML::Node& n, std::string where) : n_(n), where_(std::move(where)) {}
  Result<int> Positive(const std::string& key, bool zero_ok = false) {
    LAW_ASSIGN_OR_RETURN(YAML::Node v, Required(key));
    int x = 0;
    try {
      x = v.as<int>();
    } catch (const YAML::Exception&) {
      return Status::InvalidArgument("{}: {}: '{}' is not a whole number", where_, key, Text(v));
    }
    if (x < 0 || (x == 0 && !zero_ok))
      return Status::InvalidArgument("{}: {}: {} must be {}", where_, key, x, zero_ok ? ">= 0" : "> 0");
    return x;
  }
  Result<std::string> String(const std::string& key) {
    LAW_ASSIGN_OR_RETURN(YAML::Node v, Required(key));
    if (!v.IsScalar()) return Status::InvalidArgument("{}: {}: expected a string", where_, key);
    return v.as<std::string>();
  }
  Result<YAML::Node> Required(const std::string& key) {
    seen_.insert(key);
    if (!n_[key]) return Status::InvalidArgument("{}: missing field '{}'", where_, key);
    return n_[key];
  }
  bool Has(const std::string& key) const { return static_cast<bool>(n_[key]); }
  Status NoOthers() const {
    for (const auto& kv : n_) {
      const std::string k = kv.first.as<std::string>();
      if (!seen_.count(k)) return Status::InvalidArgument("{}: unknown field '{}'", where_, k);
    }
    return Status::Ok();
  }
  const std::string& where() const { return where_; }

 private:
  static std::string Text(const YAML::Node& v) { return v.IsScalar() ? v.as<std::string>() : "(not a scalar)"; }
  YAML::Node n_;
  std::string where_;
  std::set<std::string> seen_;
};

Result<Preset> ParsePreset(const std::string& name, const YAML::Node& n, const std::string& path) {
  const std::string where = path + ": preset " + name;
  if (!n.IsMap()) return Status::InvalidArgument("{}: expected a mapping of fields", where);
  Fields f(n, where);
  Preset p;
  p.name = name;
  LAW_ASSIGN_OR_RETURN(p.config, f.String("config"));
  {
    LAW_ASSIGN_OR_RETURN(YAML::Node d, f.Required("dataset"));
    if (!d.IsMap()) return Status::InvalidArgument("{}: dataset: expected a mapping", where);
    Fields g(d, where + ": dataset");
    LAW_ASSIGN_OR_RETURN(p.dataset.houses, g.Positive("houses"));
    LAW_ASSIGN_OR_RETURN(p.dataset.val_unseen_houses, g.Positive("val_unseen_houses"));
    LAW_ASSIGN_OR_RETURN(p.dataset.episodes_per_house, g.Positive("episodes_per_house"));
    LAW_ASSIGN_OR_RETURN(p.dataset.val_episodes_per_house, g.Positive("val_episodes_per_house"));
    if (g.Has("two_floor_every")) {
      LAW_ASSIGN_OR_RETURN(p.dataset.two_floor_every, g.Positive("two_floor_every", /*zero_ok=*/true));
    }
    LAW_RETURN_IF_ERROR(g.NoOthers());
  }
  if (f.Has("pretrain")) {
    LAW_ASSIGN_OR_RETURN(YAML::Node t, f.Required("pretrain"));
    if (!t.IsMap()) return Status::InvalidArgument("{}: pretrain: expected a mapping", where);
    Fields g(t, where + ": pretrain");
    Pretraining pt;
    LAW_ASSIGN_OR_RETURN(pt.frames, g.Positive("frames"));
    LAW_ASSIGN_OR_RETURN(pt.epochs, g.Positive("epochs"));
    LAW_RETURN_IF_ERROR(g.NoOthers());
    p.pretrain = pt;
  }
  LAW_ASSIGN_OR_RETURN(p.select, f.Positive("select"));
  LAW_ASSIGN_OR_RETURN(p.seeds, f.String("seeds"));
  static const std::regex kSeeds("([1-9][0-9]*-)?[1-9][0-9]*");
  if (!std::regex_match(p.seeds, kSeeds))
    return Status::InvalidArgument("{}: seeds: '{}' is not N or A-B", where, p.seeds);
  {
    LAW_ASSIGN_OR_RETURN(YAML::Node parts, f.Required("parts"));
    if (!parts.IsSequence() || parts.size() == 0)
      return Status::InvalidArgument("{}: parts: expected a list of main, ablation, r2r-like", where);
    for (const auto& part : parts) {
      const std::string s = part.IsScalar() ? part.as<std::string>() : "(not a scalar)";
      if (s != "main" && s != "ablation" && s != "r2r-like")
        return Status::InvalidArgument("{}: parts: unknown part '{}' (main, ablation, r2r-like)", where, s);
      p.parts.push_back(s);
    }
  }
  if (f.Has("pack")) {
    LAW_ASSIGN_OR_RETURN(p.pack, f.String("pack"));
  }
  LAW_RETURN_IF_ERROR(f.NoOthers());
  return p;
}

}  // namespace

std::vector<std::string> Preset::GenFlags() const {
  std::vector<std::string> g = {"--houses",
                                std::to_string(dataset.houses),
                                "--val-unseen-houses",
                                std::to_string(dataset.val_unseen_houses),
                                "--episodes-per-house",
                                std::to_string(dataset.episodes_per_house),
                                "--val-episodes-per-house",
                                std::to_string(dataset.val_episodes_per_house)};
  if (dataset.two_floor_every) {
    g.push_back("--two-floor-every");
    g.push_back(std::to_string(*dataset.two_floor_every));
  }
  return g;
}

std::vector<std::string> Preset::PretrainFlags() const {
  if (!pretrain) return {};
  return {"--frames", std::to_string(pretrain->frames), "--epochs", std::to_string(pretrain->epochs)};
}

Result<std::map<std::string, Preset>> LoadPresets(const std::string& path) {
  LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(path));
  YAML::Node root;
  try {
    root = YAML::Load(text);
  } catch (const YAML::Exception& e) {
    return Status::InvalidArgument("{}: not valid YAML: {}", path, e.what());
  }
  if (!root.IsMap() || root.size() == 0) return Status::InvalidArgument("{}: expected a mapping of presets", path);
  std::map<std::string, Preset> out;
  for (const auto& kv : root) {
    const std::string name = kv.first.as<std::string>();
    try {
      LAW_ASSIGN_OR_RETURN(Preset p, ParsePreset(name, kv.second, path));
      out.emplace(name, std::move(p));
    } catch (const YAML::Exception& e) {
      return Status::InvalidArgument("{}: preset {}: {}", path, name, e.what());
    }
  }
  return out;
}

Result<Preset> LoadPreset(const std::string& path, const std::string& name) {
  LAW_ASSIGN_OR_RETURN(auto all, LoadPresets(path));
  if (auto it = all.find(name); it != all.end()) return it->second;
  std::string names;
  for (const auto& [n, p] : all) names += (names.empty() ? "" : ", ") + n;
  return Status::InvalidArgument("{}: no preset '{}' (presets: {})", path, name, names);
}

std::string ShellAssignments(const Preset& p) {
  std::string parts;
  for (const auto& s : p.parts) parts += (parts.empty() ? "" : ",") + s;
  return "CONFIG=" + Quote(p.config) + "\nGEN=" + Array(p.GenFlags()) + "\nPRETRAIN=" + Array(p.PretrainFlags()) +
         "\nSELECT=" + std::to_string(p.select) + "\nPRESET_SEEDS=" + Quote(p.seeds) +
         "\nPRESET_PARTS=" + Quote(parts) + "\nPRESET_PACK=" + Quote(p.pack) + "\n";
}

}  // namespace law::tools::experiment
