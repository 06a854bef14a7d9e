#include "tools/experiment_summary.h"

#include <fmt/format.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <thread>

#include "common/core/fileio.h"

namespace law::tools::experiment {

using core::Result;
using core::Status;
using json = nlohmann::ordered_json;
namespace fs = std::filesystem;

namespace {

// A number in a file of its own (a wall time, an iteration), or null.
json NumberIn(const fs::path& p) {
  std::ifstream in(p);
  double x = 0;
  if (!(in >> x)) return nullptr;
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

// JSON as Python's json.dumps writes it (", " and ": "), for the dataset's
// description, which reports quote.
std::string PythonDump(const json& j) {
  if (j.is_object()) {
    std::string out = "{";
    bool first = true;
    for (const auto& [k, v] : j.items()) {
      out += (first ? "" : ", ") + json(k).dump() + ": " + PythonDump(v);
      first = false;
    }
    return out + "}";
  }
  if (j.is_array()) {
    std::string out = "[";
    for (size_t i = 0; i < j.size(); ++i) out += (i ? ", " : "") + PythonDump(j[i]);
    return out + "]";
  }
  return j.dump();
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

Result<json> DatasetEntry(const fs::path& out, const std::string& name, const std::string& gen) {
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
  json ds = {{"name", name},
             {"dir", d},
             {"r2r_like", preset == "r2r-like"},
             {"gen_command", fmt::format("law dataset gen --out {} --preset {} --seed 0 {}", d, preset, gen)},
             {"description", preset + " preset (" + PythonDump(g["generator"]) + ")"},
             {"generation", d + "/generation.json"},
             {"pretrain_wall_s", NumberIn(out / d / "pretrain_wall_s")}};
  json stats = json::object();
  for (const char* s : {"train", "val_seen", "val_unseen", "test"})
    if (fs::exists(out / d / fmt::format("stats-{}.json", s))) stats[s] = fmt::format("{}/stats-{}.json", d, s);
  ds["stats"] = stats;
  // "stop_radius R lookahead L" (absent: made at 0.5 m, before the file existed).
  json settings = nullptr;
  if (std::ifstream in(out / d / "oracle-settings"); in) {
    settings = json::object();
    std::string k;
    double v = 0;
    while (in >> k >> v) settings[k] = v;
  }
  ds["oracle_settings"] = settings;
  json oracles = json::array();
  for (const char* o : {"goal", "law-pano", "law-step"})
    for (const char* s : {"val_seen", "val_unseen"})
      oracles.push_back({{"oracle", o}, {"split", s}, {"results", fmt::format("{}/oracle-{}-{}.json", d, o, s)}});
  ds["oracles"] = oracles;
  return ds;
}

json RunEntry(const fs::path& out, const SummaryCall::RunId& r, int select) {
  const std::string rd = fmt::format("runs/{}-{}-s{}", r.dataset, r.supervision, r.seed);
  json evals = json::array();
  // Directories sorted, then their files: the order of the sorted paths (the
  // names are ckpt-NNNNNN, of one width).
  for (const auto& c : Entries(out / rd / "eval", "ckpt-", "", /*directories=*/true)) {
    const std::string it = c.filename().string();
    for (const auto& f : Entries(c, "", ".json")) {
      const std::string file = f.filename().string();
      evals.push_back({{"checkpoint", fmt::format("{}/checkpoints/{}.law", rd, it)},
                       {"iteration", std::stoi(it.substr(it.find('-') + 1))},
                       {"split", file.substr(0, file.size() - 5)},
                       {"results", fs::relative(f, out).string()}});
    }
  }
  json selection = json::array();
  for (const auto& f : Entries(out / rd / "select", "ckpt-", ".json")) {
    const std::string file = f.filename().string();
    selection.push_back({{"checkpoint", fmt::format("{}/checkpoints/{}.law", rd, file.substr(0, file.size() - 5))},
                         {"iteration", std::stoi(file.substr(5, 6))},
                         {"results", fs::relative(f, out).string()}});
  }
  const json sel = NumberIn(out / rd / "selected_iteration");
  return {{"name", fmt::format("{}/{}/seed{}", r.dataset, r.supervision, r.seed)},
          {"dataset", r.dataset},
          {"supervision", r.supervision},
          {"seed", r.seed},
          {"run_dir", rd},
          {"wall_s", NumberIn(out / rd / "train_wall_s")},
          {"eval_wall_s", NumberIn(out / rd / "eval_wall_s")},
          {"metrics", rd + "/metrics/learner.jsonl"},
          {"evals", evals},
          {"selection",
           {{"split", "val_seen"},
            {"episodes", select},
            {"evals", selection},
            {"selected_iteration", sel.is_null() ? json(nullptr) : json(static_cast<int64_t>(sel.get<double>()))}}}};
}

}  // namespace

Status WriteSummary(const SummaryCall& call) {
  const fs::path out(call.out);
  json commands = json::array();
  if (std::ifstream in(out / "commands"); in) {
    for (std::string line; std::getline(in, line);) {
      line.erase(0, line.find_first_not_of(" \t"));
      line.erase(line.find_last_not_of(" \t\r") + 1);
      if (!line.empty()) commands.push_back(line);
    }
  } else {
    commands.push_back(call.command);
  }
  json s = {{"experiment", "law-vs-goal"}, {"preset", call.preset},
            {"commit", call.commit},       {"started", call.started},
            {"wall_s", call.wall_s},       {"host", {{"cores", std::thread::hardware_concurrency()}, {"cpu", Cpu()}}},
            {"commands", commands},        {"config", "config.yaml"},
            {"datasets", json::array()},   {"runs", json::array()}};
  if (fs::exists(out / "preregistration.json")) s["preregistration"] = "preregistration.json";
  if (fs::exists(out / "test_looks.jsonl")) s["test_looks"] = "test_looks.jsonl";
  std::set<std::string> names;
  for (const auto& r : call.runs) names.insert(r.dataset);
  for (const auto& n : names) {
    LAW_ASSIGN_OR_RETURN(json d, DatasetEntry(out, n, call.gen));
    s["datasets"].push_back(std::move(d));
  }
  for (const auto& r : call.runs) s["runs"].push_back(RunEntry(out, r, call.select));
  return core::WriteFileAtomic((out / "summary.json").string(), s.dump(1));
}

}  // namespace law::tools::experiment
