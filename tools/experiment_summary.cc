#include "tools/experiment_summary.h"

#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "common/core/fileio.h"
#include "tools/json_fields.h"

namespace law::tools::experiment {

using core::Result;
using core::Status;
using json = nlohmann::ordered_json;  // written: fields in the schema's order
using plain_json = nlohmann::json;    // read (tools/json_fields.h)
namespace fs = std::filesystem;

namespace {

// A number in a file of its own (a wall time, an iteration), or NaN.
double NumberIn(const fs::path& p) {
  std::ifstream in(p);
  double x = 0;
  if (!(in >> x)) return NAN;
  return x;
}

std::string Cpu() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) {
      std::string v = line.substr(line.find(':') + 1);
      v.erase(0, v.find_first_not_of(" \t"));
      return v;
    }
  return "unknown";
}

// The sorted regular files (or directories) directly in `dir` matching prefix*suffix.
std::vector<fs::path> Entries(const fs::path& dir, const std::string& prefix, const std::string& suffix,
                              bool directories = false) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string n = e.path().filename().string();
    if ((directories ? e.is_directory() : e.is_regular_file()) && n.size() >= prefix.size() + suffix.size() &&
        n.rfind(prefix, 0) == 0 && n.compare(n.size() - suffix.size(), suffix.size(), suffix) == 0)
      out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

Result<Summary::DatasetEntry> ScanDataset(const fs::path& out, const std::string& name, const std::string& gen) {
  const std::string d = "datasets/" + name;
  const fs::path gen_path = out / d / "generation.json";
  LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(gen_path.string()));
  json g;
  try {
    g = json::parse(text);
  } catch (const std::exception& e) {
    return Status::Corruption("{}: not valid JSON: {}", gen_path.string(), e.what());
  }
  if (!g.contains("preset") || !g["preset"].is_string() || !g.contains("generator"))
    return Status::Corruption("{}: no 'preset' and 'generator'", gen_path.string());
  const std::string preset = g["preset"];
  Summary::DatasetEntry ds;
  ds.name = name;
  ds.dir = d;
  ds.r2r_like = preset == "r2r-like";
  ds.gen_command = fmt::format("law dataset gen --out {} --preset {} --seed 0 {}", d, preset, gen);
  ds.description = preset + " preset (" + PythonJson(g["generator"]) + ")";
  ds.generation = d + "/generation.json";
  ds.pretrain_wall_s = NumberIn(out / d / "pretrain_wall_s");
  for (const char* s : {"train", "val_seen", "val_unseen", "test"})
    if (fs::exists(out / d / fmt::format("stats-{}.json", s)))
      ds.stats.emplace_back(s, fmt::format("{}/stats-{}.json", d, s));
  // "stop_radius R lookahead L" (absent: made at 0.5 m, before the file existed).
  if (std::ifstream in(out / d / "oracle-settings"); in) {
    std::string k;
    double v = 0;
    while (in >> k >> v) {
      if (k == "stop_radius") ds.oracle_stop_radius = v;
      if (k == "lookahead") ds.oracle_lookahead = v;
    }
    if (!std::isfinite(ds.oracle_stop_radius) || !std::isfinite(ds.oracle_lookahead))
      return Status::Corruption("{}: expected 'stop_radius R lookahead L'", (out / d / "oracle-settings").string());
  }
  for (const char* o : {"goal", "law-pano", "law-step"})
    for (const char* s : {"val_seen", "val_unseen"})
      ds.oracles.push_back({o, s, fmt::format("{}/oracle-{}-{}.json", d, o, s)});
  return ds;
}

// The iteration a checkpoint's name says (ckpt-NNNNNN, the name of `path` without
// `suffix`); anything else there is an error naming it.
Result<int64_t> CheckpointIteration(const fs::path& path, const std::string& suffix) {
  const std::string name = path.filename().string();
  const std::string digits = name.substr(5, name.size() - 5 - suffix.size());
  int64_t it = -1;
  const auto r = std::from_chars(digits.data(), digits.data() + digits.size(), it);
  if (digits.empty() || r.ec != std::errc() || r.ptr != digits.data() + digits.size() || it < 0)
    return Status::InvalidArgument("{}: not a checkpoint's name (ckpt-NNNNNN{})", path.string(), suffix);
  return it;
}

Result<Summary::RunEntry> ScanRun(const fs::path& out, const SummaryCall::RunId& r, int select) {
  Summary::RunEntry run;
  const std::string rd = fmt::format("runs/{}-{}-s{}", r.dataset, r.supervision, r.seed);
  // Directories sorted, then their files: the order of the sorted paths (the
  // names are ckpt-NNNNNN, of one width).
  for (const auto& c : Entries(out / rd / "eval", "ckpt-", "", /*directories=*/true)) {
    LAW_ASSIGN_OR_RETURN(const int64_t it, CheckpointIteration(c, ""));
    for (const auto& f : Entries(c, "", ".json")) {
      const std::string file = f.filename().string();
      run.evals.push_back({fmt::format("{}/checkpoints/{}.law", rd, c.filename().string()), it,
                           file.substr(0, file.size() - 5), fs::relative(f, out).string()});
    }
  }
  Summary::Selection sel;
  sel.split = "val_seen";
  sel.episodes = select;
  for (const auto& f : Entries(out / rd / "select", "ckpt-", ".json")) {
    const std::string file = f.filename().string();
    LAW_ASSIGN_OR_RETURN(const int64_t it, CheckpointIteration(f, ".json"));
    sel.evals.push_back({fmt::format("{}/checkpoints/{}.law", rd, file.substr(0, file.size() - 5)), it, "",
                         fs::relative(f, out).string()});
  }
  const double chosen = NumberIn(out / rd / "selected_iteration");
  if (std::isfinite(chosen)) sel.selected_iteration = static_cast<int64_t>(chosen);
  run.name = fmt::format("{}/{}/seed{}", r.dataset, r.supervision, r.seed);
  run.dataset = r.dataset;
  run.supervision = r.supervision;
  run.seed = r.seed;
  run.run_dir = rd;
  run.wall_s = NumberIn(out / rd / "train_wall_s");
  run.eval_wall_s = NumberIn(out / rd / "eval_wall_s");
  run.metrics = rd + "/metrics/learner.jsonl";
  run.selection = std::move(sel);
  return run;
}

// ---- summary.json <-> Summary

// A number, or null for NaN (what nlohmann writes for NaN too, said here).
json Number(double x) { return std::isfinite(x) ? json(x) : json(nullptr); }

json EvalsJson(const std::vector<Summary::EvalEntry>& evals) {
  json out = json::array();
  for (const auto& e : evals) {
    json j = {{"checkpoint", e.checkpoint}, {"iteration", e.iteration}};
    if (!e.split.empty()) j["split"] = e.split;
    j["results"] = e.results;
    out.push_back(std::move(j));
  }
  return out;
}

json ToJson(const Summary& s) {
  json j = {{"experiment", s.experiment},
            {"preset", s.preset},
            {"commit", s.commit},
            {"started", s.started},
            {"wall_s", Number(s.wall_s)}};
  if (s.host_cores >= 0 || !s.host_cpu.empty()) j["host"] = {{"cores", s.host_cores}, {"cpu", s.host_cpu}};
  j["commands"] = s.commands;
  if (!s.config.empty()) j["config"] = s.config;
  json datasets = json::array();
  for (const auto& d : s.datasets) {
    json dj = {{"name", d.name}, {"dir", d.dir}};
    if (d.r2r_like) dj["r2r_like"] = *d.r2r_like;
    dj["gen_command"] = d.gen_command;
    dj["description"] = d.description;
    dj["generation"] = d.generation;
    dj["pretrain_wall_s"] = Number(d.pretrain_wall_s);
    json stats = json::object();
    for (const auto& [split, path] : d.stats) stats[split] = path;
    dj["stats"] = stats;
    dj["oracle_settings"] =
        std::isfinite(d.oracle_stop_radius) || std::isfinite(d.oracle_lookahead)
            ? json{{"stop_radius", Number(d.oracle_stop_radius)}, {"lookahead", Number(d.oracle_lookahead)}}
            : json(nullptr);
    json oracles = json::array();
    for (const auto& o : d.oracles)
      oracles.push_back({{"oracle", o.oracle}, {"split", o.split}, {"results", o.results}});
    dj["oracles"] = oracles;
    if (!d.data_dir.empty()) dj["data_dir"] = d.data_dir;
    datasets.push_back(std::move(dj));
  }
  j["datasets"] = datasets;
  json runs = json::array();
  for (const auto& r : s.runs) {
    json rj = {
        {"name", r.name},       {"dataset", r.dataset},       {"supervision", r.supervision},        {"seed", r.seed},
        {"run_dir", r.run_dir}, {"wall_s", Number(r.wall_s)}, {"eval_wall_s", Number(r.eval_wall_s)}};
    if (!r.metrics.empty()) rj["metrics"] = r.metrics;
    rj["evals"] = EvalsJson(r.evals);
    if (r.selection)
      rj["selection"] = {
          {"split", r.selection->split},
          {"episodes", r.selection->episodes},
          {"evals", EvalsJson(r.selection->evals)},
          {"selected_iteration",
           r.selection->selected_iteration >= 0 ? json(r.selection->selected_iteration) : json(nullptr)}};
    if (!r.made_by.empty()) rj["made_by"] = r.made_by;
    runs.push_back(std::move(rj));
  }
  j["runs"] = runs;
  if (!s.preregistration.empty()) j["preregistration"] = s.preregistration;
  if (!s.test_looks.empty()) j["test_looks"] = s.test_looks;
  if (!s.positions.empty()) j["positions"] = s.positions;
  if (!s.calls.empty()) {
    json calls = json::array();
    for (const auto& c : s.calls)
      calls.push_back({{"started", c.started}, {"wall_s", c.wall_s}, {"commit", c.commit}, {"commands", c.commands}});
    j["calls"] = calls;
  }
  if (!s.derived.empty()) j["derived"] = s.derived;
  return j;
}

Result<std::vector<std::string>> Strings(const plain_json& obj, const At& at, const std::string& key) {
  std::vector<std::string> out;
  LAW_ASSIGN_OR_RETURN(const plain_json* a, GetArray(obj, at, key, false));
  for (size_t i = 0; a && i < a->size(); ++i) {
    if (!(*a)[i].is_string()) return WrongType(at.Field(key).Index(i), "a string", (*a)[i]);
    out.push_back((*a)[i].get<std::string>());
  }
  return out;
}

// own_split: each entry names its split (a selection's list does not: its owner does).
Result<std::vector<Summary::EvalEntry>> ParseEvals(const plain_json& list, const At& at, bool own_split) {
  std::vector<Summary::EvalEntry> out;
  for (size_t i = 0; i < list.size(); ++i) {
    const plain_json& e = list[i];
    const At eat = at.Index(i);
    if (!e.is_object()) return WrongType(eat, "an object", e);
    Summary::EvalEntry ev;
    LAW_ASSIGN_OR_RETURN(ev.checkpoint, GetString(e, eat, "checkpoint", false));
    LAW_ASSIGN_OR_RETURN(ev.iteration, GetInt(e, eat, "iteration", true));
    if (own_split) {
      LAW_ASSIGN_OR_RETURN(ev.split, GetString(e, eat, "split", true));
    }
    LAW_ASSIGN_OR_RETURN(ev.results, GetString(e, eat, "results", true));
    out.push_back(std::move(ev));
  }
  return out;
}

// The splits in the order the experiment lists them; others after, by name.
int SplitRank(const std::string& split) {
  static const char* kOrder[] = {"train", "val_seen", "val_unseen", "test"};
  for (int i = 0; i < 4; ++i)
    if (split == kOrder[i]) return i;
  return 4;
}

Result<Summary::DatasetEntry> ParseDataset(const plain_json& d, const At& at) {
  if (!d.is_object()) return WrongType(at, "an object", d);
  Summary::DatasetEntry ds;
  LAW_ASSIGN_OR_RETURN(ds.name, GetString(d, at, "name", true));
  LAW_ASSIGN_OR_RETURN(ds.dir, GetString(d, at, "dir", true));
  LAW_ASSIGN_OR_RETURN(ds.data_dir, GetString(d, at, "data_dir", false));
  LAW_ASSIGN_OR_RETURN(ds.pretrain_wall_s, GetNumber(d, at, "pretrain_wall_s", false));
  LAW_ASSIGN_OR_RETURN(ds.gen_command, GetString(d, at, "gen_command", false));
  LAW_ASSIGN_OR_RETURN(ds.description, GetString(d, at, "description", false));
  LAW_ASSIGN_OR_RETURN(ds.generation, GetString(d, at, "generation", false));
  LAW_ASSIGN_OR_RETURN(const plain_json* oracle, Get(d, at, "oracle_settings", false));
  if (oracle) {
    if (!oracle->is_object()) return WrongType(at.Field("oracle_settings"), "an object", *oracle);
    LAW_ASSIGN_OR_RETURN(ds.oracle_stop_radius, GetNumber(*oracle, at.Field("oracle_settings"), "stop_radius", true));
    LAW_ASSIGN_OR_RETURN(ds.oracle_lookahead, GetNumber(*oracle, at.Field("oracle_settings"), "lookahead", true));
  }
  if (auto r = d.find("r2r_like"); r != d.end() && !r->is_null()) {
    if (!r->is_boolean()) return WrongType(at.Field("r2r_like"), "a bool", *r);
    ds.r2r_like = r->get<bool>();
  }
  LAW_ASSIGN_OR_RETURN(const plain_json* stats, Get(d, at, "stats", false));
  if (stats) {
    if (!stats->is_object()) return WrongType(at.Field("stats"), "an object", *stats);
    for (const auto& [split, path] : stats->items()) {
      if (path.is_null()) continue;
      if (!path.is_string()) return WrongType(at.Field("stats").Field(split), "a path", path);
      ds.stats.emplace_back(split, path.get<std::string>());
    }
    std::stable_sort(ds.stats.begin(), ds.stats.end(),
                     [](const auto& a, const auto& b) { return SplitRank(a.first) < SplitRank(b.first); });
  }
  LAW_ASSIGN_OR_RETURN(const plain_json* oracles, GetArray(d, at, "oracles", false));
  for (size_t i = 0; oracles && i < oracles->size(); ++i) {
    const plain_json& o = (*oracles)[i];
    const At oat = at.Field("oracles").Index(i);
    if (!o.is_object()) return WrongType(oat, "an object", o);
    Summary::OracleEntry r;
    LAW_ASSIGN_OR_RETURN(r.oracle, GetString(o, oat, "oracle", true));
    LAW_ASSIGN_OR_RETURN(r.split, GetString(o, oat, "split", true));
    LAW_ASSIGN_OR_RETURN(r.results, GetString(o, oat, "results", true));
    ds.oracles.push_back(std::move(r));
  }
  return ds;
}

Result<Summary::RunEntry> ParseRun(const plain_json& r, const At& at) {
  if (!r.is_object()) return WrongType(at, "an object", r);
  Summary::RunEntry run;
  LAW_ASSIGN_OR_RETURN(run.name, GetString(r, at, "name", true));
  LAW_ASSIGN_OR_RETURN(run.dataset, GetString(r, at, "dataset", true));
  LAW_ASSIGN_OR_RETURN(run.supervision, GetString(r, at, "supervision", true));
  LAW_ASSIGN_OR_RETURN(run.seed, GetInt(r, at, "seed", true));
  LAW_ASSIGN_OR_RETURN(run.run_dir, GetString(r, at, "run_dir", true));
  LAW_ASSIGN_OR_RETURN(run.wall_s, GetNumber(r, at, "wall_s", false));
  LAW_ASSIGN_OR_RETURN(run.eval_wall_s, GetNumber(r, at, "eval_wall_s", false));
  LAW_ASSIGN_OR_RETURN(run.metrics, GetString(r, at, "metrics", false));
  LAW_ASSIGN_OR_RETURN(run.made_by, GetString(r, at, "made_by", false));
  LAW_ASSIGN_OR_RETURN(const plain_json* evals, GetArray(r, at, "evals", true));
  LAW_ASSIGN_OR_RETURN(run.evals, ParseEvals(*evals, at.Field("evals"), /*own_split=*/true));
  LAW_ASSIGN_OR_RETURN(const plain_json* sel, Get(r, at, "selection", false));
  if (sel) {
    const At sat = at.Field("selection");
    if (!sel->is_object()) return WrongType(sat, "an object", *sel);
    Summary::Selection s;
    LAW_ASSIGN_OR_RETURN(s.split, GetString(*sel, sat, "split", true));
    LAW_ASSIGN_OR_RETURN(s.episodes, GetInt(*sel, sat, "episodes", true));
    LAW_ASSIGN_OR_RETURN(const plain_json* sevals, GetArray(*sel, sat, "evals", true));
    LAW_ASSIGN_OR_RETURN(s.evals, ParseEvals(*sevals, sat.Field("evals"), /*own_split=*/false));
    LAW_ASSIGN_OR_RETURN(s.selected_iteration, GetInt(*sel, sat, "selected_iteration", false, -1));
    run.selection = std::move(s);
  }
  return run;
}

}  // namespace

Result<Summary> ReadSummary(const std::string& path, const std::string& named_by) {
  LAW_ASSIGN_OR_RETURN(plain_json j, ParseJsonFile(path, named_by));
  const At at{path, ""};
  Summary s;
  LAW_ASSIGN_OR_RETURN(s.experiment, GetString(j, at, "experiment", false));
  LAW_ASSIGN_OR_RETURN(s.preset, GetString(j, at, "preset", false));
  LAW_ASSIGN_OR_RETURN(s.commit, GetString(j, at, "commit", false));
  LAW_ASSIGN_OR_RETURN(s.started, GetString(j, at, "started", false));
  LAW_ASSIGN_OR_RETURN(s.wall_s, GetNumber(j, at, "wall_s", false));
  LAW_ASSIGN_OR_RETURN(const plain_json* host, Get(j, at, "host", false));
  if (host) {
    if (!host->is_object()) return WrongType(at.Field("host"), "an object", *host);
    LAW_ASSIGN_OR_RETURN(s.host_cores, GetInt(*host, at.Field("host"), "cores", false, -1));
    LAW_ASSIGN_OR_RETURN(s.host_cpu, GetString(*host, at.Field("host"), "cpu", false));
  }
  LAW_ASSIGN_OR_RETURN(s.commands, Strings(j, at, "commands"));
  LAW_ASSIGN_OR_RETURN(s.config, GetString(j, at, "config", false));
  LAW_ASSIGN_OR_RETURN(s.derived, GetString(j, at, "derived", false));
  LAW_ASSIGN_OR_RETURN(s.positions, GetString(j, at, "positions", false));
  LAW_ASSIGN_OR_RETURN(s.preregistration, GetString(j, at, "preregistration", false));
  LAW_ASSIGN_OR_RETURN(s.test_looks, GetString(j, at, "test_looks", false));
  LAW_ASSIGN_OR_RETURN(const plain_json* calls, GetArray(j, at, "calls", false));
  for (size_t i = 0; calls && i < calls->size(); ++i) {
    const At cat = at.Field("calls").Index(i);
    const plain_json& c = (*calls)[i];
    if (!c.is_object()) return WrongType(cat, "an object", c);
    Summary::Call call;
    LAW_ASSIGN_OR_RETURN(call.started, GetString(c, cat, "started", true));
    LAW_ASSIGN_OR_RETURN(call.wall_s, GetNumber(c, cat, "wall_s", true));
    LAW_ASSIGN_OR_RETURN(call.commit, GetString(c, cat, "commit", true));
    LAW_ASSIGN_OR_RETURN(call.commands, Strings(c, cat, "commands"));
    s.calls.push_back(std::move(call));
  }
  LAW_ASSIGN_OR_RETURN(const plain_json* datasets, GetArray(j, at, "datasets", true));
  for (size_t i = 0; i < datasets->size(); ++i) {
    LAW_ASSIGN_OR_RETURN(auto d, ParseDataset((*datasets)[i], at.Field("datasets").Index(i)));
    s.datasets.push_back(std::move(d));
  }
  LAW_ASSIGN_OR_RETURN(const plain_json* runs, GetArray(j, at, "runs", true));
  for (size_t i = 0; i < runs->size(); ++i) {
    LAW_ASSIGN_OR_RETURN(auto r, ParseRun((*runs)[i], at.Field("runs").Index(i)));
    s.runs.push_back(std::move(r));
  }
  return s;
}

Status WriteSummaryFile(const std::string& path, const Summary& s) {
  return core::WriteFileAtomic(path, PythonJson(ToJson(s), {.indent = 1}));
}

Result<Summary> ScanExperiment(const SummaryCall& call) {
  const fs::path out(call.out);
  Summary s;
  if (std::ifstream in(out / "commands"); in) {
    for (std::string line; std::getline(in, line);) {
      line.erase(0, line.find_first_not_of(" \t"));
      line.erase(line.find_last_not_of(" \t\r") + 1);
      if (!line.empty()) s.commands.push_back(line);
    }
  } else {
    s.commands.push_back(call.command);
  }
  s.experiment = "law-vs-goal";
  s.preset = call.preset;
  s.commit = call.commit;
  s.started = call.started;
  s.wall_s = call.wall_s;
  s.host_cores = std::thread::hardware_concurrency();
  s.host_cpu = Cpu();
  s.config = "config.yaml";
  if (fs::exists(out / "preregistration.json")) s.preregistration = "preregistration.json";
  if (fs::exists(out / "test_looks.jsonl")) s.test_looks = "test_looks.jsonl";
  std::set<std::string> names;
  for (const auto& r : call.runs) names.insert(r.dataset);
  for (const auto& n : names) {
    LAW_ASSIGN_OR_RETURN(auto d, ScanDataset(out, n, call.gen));
    s.datasets.push_back(std::move(d));
  }
  for (const auto& r : call.runs) {
    LAW_ASSIGN_OR_RETURN(auto run, ScanRun(out, r, call.select));
    s.runs.push_back(std::move(run));
  }
  return s;
}

Status WriteSummary(const SummaryCall& call) {
  LAW_ASSIGN_OR_RETURN(Summary s, ScanExperiment(call));
  return WriteSummaryFile((fs::path(call.out) / "summary.json").string(), s);
}

}  // namespace law::tools::experiment
