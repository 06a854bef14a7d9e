// The experiment's pack (tools/experiment_pack.h).
#include "tools/experiment_pack.h"

#include <fmt/format.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <tuple>

#include "common/core/fileio.h"
#include "common/monitor/metrics_log.h"
#include "tools/experiment_summary.h"
#include "tools/json_fields.h"
#include "tools/preregistration.h"

namespace law::tools::experiment {

using core::Result;
using core::Status;
using json = nlohmann::ordered_json;  // the files keep their fields' order
namespace fs = std::filesystem;

namespace {

const PythonStyle kCompact{.item = ",", .key = ":"};

// A config file's settings (ConfigSettings: its lines without comments and blank lines).
Result<std::vector<std::string>> Settings(const fs::path& path) {
  LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(path.string()));
  return ConfigSettings(text);
}

// x rounded to 5 decimals as a decimal string would have it (correctly rounded).
double Round5(double x) {
  char buf[512];
  std::snprintf(buf, sizeof(buf), "%.5f", x);
  return std::strtod(buf, nullptr);
}

Status CopyFile(const fs::path& src, const fs::path& dst) {
  std::error_code ec;
  fs::create_directories(dst.parent_path(), ec);
  if (!ec) fs::copy_file(src, dst, fs::copy_options::overwrite_existing, ec);
  if (ec) return Status::IoError("copying {} to {}: {}", src.string(), dst.string(), ec.message());
  return Status::Ok();
}

// src (a file or a directory) to dst, when it exists.
Status CopyIfPresent(const fs::path& src, const fs::path& dst) {
  if (!fs::is_directory(src)) return fs::exists(src) ? CopyFile(src, dst) : Status::Ok();
  std::error_code ec;
  fs::create_directories(dst.parent_path(), ec);
  if (!ec) fs::copy(src, dst, fs::copy_options::recursive, ec);
  if (ec) return Status::IoError("copying {} to {}: {}", src.string(), dst.string(), ec.message());
  return Status::Ok();
}

Status MakeDirs(const fs::path& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return Status::IoError("{}: cannot create: {}", dir.string(), ec.message());
  return Status::Ok();
}

// The non-blank lines of a text file, each without its '\n'.
Result<std::vector<std::string>> Lines(const fs::path& path) {
  LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(path.string()));
  std::vector<std::string> out;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);)
    if (line.find_first_not_of(" \t\r") != std::string::npos) out.push_back(line);
  return out;
}

// Seed by seed, in the script's order of parts (main, ablation, r2r-like).
std::tuple<int64_t, size_t, std::string> RunOrder(const Summary::RunEntry& r) {
  static const std::pair<const char*, const char*> kOrder[] = {
      {"benchmark", "goal"},  {"benchmark", "law-pano"}, {"benchmark", "law-step"}, {"benchmark", "law-2"},
      {"benchmark", "law-4"}, {"r2r-like", "goal"},      {"r2r-like", "law-pano"}};
  size_t part = std::size(kOrder);
  for (size_t i = 0; i < std::size(kOrder); ++i)
    if (r.dataset == kOrder[i].first && r.supervision == kOrder[i].second) part = i;
  return {r.seed, part, r.name};
}

// What packing one experiment directory into one pack directory takes.
class Packer {
 public:
  Packer(fs::path out, fs::path dest) : out_(std::move(out)), dest_(std::move(dest)) {}

  // OUT/rel, packed, as dest/rel.gz; returns rel.gz.
  Result<std::string> Results(const std::string& rel) {
    const fs::path src = out_ / rel;
    LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(src.string()));
    LAW_ASSIGN_OR_RETURN(std::string packed, PackResults(text, src.string()));
    LAW_RETURN_IF_ERROR(Put(rel + ".gz", packed));
    return rel + ".gz";
  }

  // The learner's metrics, only what the report reads of them.
  Status Metrics(const fs::path& src, const std::string& rel) {
    LAW_ASSIGN_OR_RETURN(std::vector<nlohmann::json> lines, monitor::ReadJsonLines(src.string()));
    std::string text;
    for (const auto& l : lines) {
      json kept = json::object();
      for (const char* k : {"t", "phase", "stored", "ingest_trajectories_per_s", "ingest_steps_per_s"})
        if (l.contains(k)) kept[k] = json(l[k]);
      text += PythonJson(kept, kCompact) + "\n";
    }
    return Put(rel, text);
  }

  Status Put(const std::string& rel, const std::string& text) {
    LAW_RETURN_IF_ERROR(MakeDirs((dest_ / rel).parent_path()));
    return core::WriteMaybeGzipAtomic((dest_ / rel).string(), text);
  }

 private:
  fs::path out_, dest_;
};

// Removes the half-written pack unless it was swapped in.
struct RemoveUnlessKept {
  fs::path dir;
  bool keep = false;
  ~RemoveUnlessKept() {
    std::error_code ec;
    if (!keep) fs::remove_all(dir, ec);
  }
};

}  // namespace

Result<std::string> PackResults(const std::string& results_json, const std::string& origin) {
  json r = json::parse(results_json, nullptr, /*allow_exceptions=*/false);
  if (r.is_discarded()) return Status::Corruption("{}: not valid JSON", origin);
  if (!r.is_object() || !r.contains("episodes") || !r["episodes"].is_array())
    return Status::Corruption("{}: expected an object with an 'episodes' list", origin);
  json& episodes = r["episodes"];
  for (size_t i = 0; i < episodes.size(); ++i) {
    json& e = episodes[i];
    if (!e.is_object() || !e.contains("metrics") || !e["metrics"].is_object())
      return Status::Corruption("{}: episodes[{}]: expected an object with 'metrics'", origin, i);
    e.erase("actions");  // the summary keeps how the episodes without a STOP ended
    for (auto& [k, v] : e["metrics"].items())
      if (v.is_number_float()) v = Round5(v.get<double>());
    if (!e.contains("positions")) continue;
    const json positions = std::move(e["positions"]);
    e.erase("positions");
    if (!positions.is_array())
      return Status::Corruption("{}: episodes[{}].positions: expected a list of [x, y, z]", origin, i);
    // As nDTW appends a position: only when it changed.
    std::vector<int64_t> mm;
    const json* last = nullptr;
    for (size_t p = 0; p < positions.size(); ++p) {
      const json& q = positions[p];
      if (!q.is_array() || q.size() != 3 || !q[0].is_number() || !q[1].is_number() || !q[2].is_number())
        return Status::Corruption("{}: episodes[{}].positions[{}]: expected [x, y, z], got {}", origin, i, p, q.dump());
      if (!last || q != *last)
        for (int c = 0; c < 3; ++c) mm.push_back(static_cast<int64_t>(std::nearbyint(q[c].get<double>() * 1000)));
      last = &q;
    }
    if (mm.empty()) continue;
    // The first point, then each point's difference from the one before.
    for (size_t k = mm.size() - 1; k >= 3; --k) mm[k] -= mm[k - 3];
    e["path_mm"] = mm;
  }
  return PythonJson(r, kCompact);
}

Status PackExperiment(const std::string& out_arg, const std::string& pack_arg, bool merge) {
  const fs::path out(out_arg);
  std::string pack_s = pack_arg;
  while (pack_s.size() > 1 && pack_s.back() == '/') pack_s.pop_back();
  const fs::path pack(pack_s);
  LAW_ASSIGN_OR_RETURN(Summary s, ReadSummary((out / "summary.json").string()));
  LAW_ASSIGN_OR_RETURN(std::vector<std::string> settings, Settings(out / s.config));

  // What the pack holds of this experiment, kept when merging.
  std::optional<Summary> old;
  if (fs::exists(pack / "summary.json")) {
    LAW_ASSIGN_OR_RETURN(Summary o, ReadSummary((pack / "summary.json").string()));
    const bool same_preset = o.experiment == s.experiment && o.preset == s.preset;
    bool same_config = fs::exists(pack / "config.yaml");
    if (same_config) {
      LAW_ASSIGN_OR_RETURN(std::vector<std::string> theirs, Settings(pack / "config.yaml"));
      same_config = theirs == settings;
    }
    if (!merge) {
      std::set<std::string> dropped;
      for (const auto& r : o.runs) dropped.insert(r.name);
      for (const auto& r : s.runs) dropped.erase(r.name);
      if (same_preset && same_config && !dropped.empty()) {
        const std::vector<std::string> names(dropped.begin(), dropped.end());
        const std::string named =
            fmt::format("{}{}", fmt::join(names.begin(), names.begin() + std::min<size_t>(3, names.size()), ", "),
                        names.size() > 3 ? ", ..." : "");
        return Status::InvalidArgument(
            "{} holds {} run(s) of this preset and config that {} does not ({}); pass --merge to keep them, or "
            "remove the pack",
            pack.string(), dropped.size(), out.string(), named);
      }
    } else if (!same_preset) {
      return Status::InvalidArgument("{} holds the {} preset's results, not {}'s; pack into another directory",
                                     pack.string(), o.preset, s.preset);
    } else if (!same_config) {
      return Status::InvalidArgument(
          "{}/config.yaml differs from {}: the runs of one pack share one config; pack into another directory",
          pack.string(), (out / s.config).string());
    } else {
      old = std::move(o);
    }
  }
  std::vector<Summary::RunEntry> old_runs;
  std::vector<Summary::DatasetEntry> old_datasets;
  if (old) {
    std::set<std::string> names, ds_names;
    for (const auto& r : s.runs) names.insert(r.name);
    for (const auto& d : s.datasets) ds_names.insert(d.name);
    for (const auto& r : old->runs)
      if (!names.count(r.name)) old_runs.push_back(r);
    for (const auto& d : old->datasets)
      if (!ds_names.count(d.name)) old_datasets.push_back(d);
  }

  // Written beside the pack, then swapped in.
  const fs::path dest = pack.string() + ".new";
  RemoveUnlessKept cleanup{dest};
  std::error_code ec;
  fs::remove_all(dest, ec);
  LAW_RETURN_IF_ERROR(MakeDirs(dest));
  if (old) {
    std::vector<std::string> kept = {"derived.json"};
    for (const auto& r : old_runs) kept.push_back(r.run_dir);
    for (const auto& d : old_datasets) kept.push_back(d.dir);
    for (const auto& rel : kept) LAW_RETURN_IF_ERROR(CopyIfPresent(pack / rel, dest / rel));
  }
  Packer put(out, dest);
  LAW_RETURN_IF_ERROR(CopyFile(out / s.config, dest / "config.yaml"));
  s.config = "config.yaml";
  for (auto& d : s.datasets) {
    d.data_dir = fs::absolute(out / d.dir).lexically_normal().string();
    if (d.data_dir.size() > 1 && d.data_dir.back() == '/') d.data_dir.pop_back();
    LAW_RETURN_IF_ERROR(MakeDirs(dest / d.dir));
    if (!d.generation.empty()) LAW_RETURN_IF_ERROR(CopyFile(out / d.generation, dest / d.generation));
    for (const auto& [split, f] : d.stats) LAW_RETURN_IF_ERROR(CopyFile(out / f, dest / f));
    for (auto& o : d.oracles) {
      LAW_ASSIGN_OR_RETURN(o.results, put.Results(o.results));
    }
  }
  for (auto& r : s.runs) {
    const std::string& rd = r.run_dir;
    LAW_RETURN_IF_ERROR(MakeDirs(dest / rd));
    if (fs::exists(out / rd / "train_log.jsonl"))
      LAW_RETURN_IF_ERROR(CopyFile(out / rd / "train_log.jsonl", dest / rd / "train_log.jsonl"));
    if (fs::exists(out / rd / "metrics" / "learner.jsonl")) {
      r.metrics = rd + "/metrics/learner.jsonl.gz";
      LAW_RETURN_IF_ERROR(put.Metrics(out / rd / "metrics" / "learner.jsonl", r.metrics));
    }
    std::vector<Summary::EvalEntry*> evals;
    for (auto& e : r.evals) evals.push_back(&e);
    if (r.selection)
      for (auto& e : r.selection->evals) evals.push_back(&e);
    for (auto* e : evals) {
      LAW_ASSIGN_OR_RETURN(e->results, put.Results(e->results));
    }
  }
  s.positions = "path_mm";  // every results file's episodes carry the path their nDTW was computed on

  // A pre-registered experiment: its registration, and every look at the test
  // split (the pack's earlier ones, merged, then this call's; each once, in order).
  if (!s.preregistration.empty()) {
    LAW_RETURN_IF_ERROR(CopyFile(out / s.preregistration, dest / "preregistration.json"));
    s.preregistration = "preregistration.json";
  }
  std::vector<std::string> looks;
  if (old && !old->test_looks.empty()) {
    LAW_ASSIGN_OR_RETURN(looks, Lines(pack / old->test_looks));
  }
  if (!s.test_looks.empty()) {
    LAW_ASSIGN_OR_RETURN(std::vector<std::string> mine, Lines(out / s.test_looks));
    for (auto& l : mine)
      if (std::find(looks.begin(), looks.end(), l) == looks.end()) looks.push_back(std::move(l));
  }
  if (!looks.empty() || !s.test_looks.empty()) {
    std::string text;
    for (const auto& l : looks) text += l + "\n";
    LAW_RETURN_IF_ERROR(core::WriteFileAtomic((dest / "test_looks.jsonl").string(), text));
    s.test_looks = "test_looks.jsonl";
  }

  // Which call of the experiment (an OUT, named by its first call's start) made each run.
  std::vector<Summary::Call> calls = {{s.started, s.wall_s, s.commit, s.commands}};
  for (auto& r : s.runs) r.made_by = s.started;
  if (old) {
    for (auto& r : old_runs)
      if (r.made_by.empty()) r.made_by = old->started;
    std::vector<Summary::Call> old_calls = old->calls;
    if (old_calls.empty()) old_calls.push_back({old->started, old->wall_s, old->commit, old->commands});
    // A call whose runs this one replaced (all of them) no longer counts.
    for (const auto& c : old_calls)
      if (c.started != s.started &&
          std::any_of(old_runs.begin(), old_runs.end(), [&](const auto& r) { return r.made_by == c.started; }))
        calls.push_back(c);
    std::stable_sort(calls.begin(), calls.end(), [](const auto& a, const auto& b) { return a.started < b.started; });
    old_runs.insert(old_runs.end(), s.runs.begin(), s.runs.end());
    s.runs = std::move(old_runs);
    std::stable_sort(s.runs.begin(), s.runs.end(),
                     [](const auto& a, const auto& b) { return RunOrder(a) < RunOrder(b); });
    old_datasets.insert(old_datasets.end(), s.datasets.begin(), s.datasets.end());
    s.datasets = std::move(old_datasets);
    std::stable_sort(s.datasets.begin(), s.datasets.end(),
                     [](const auto& a, const auto& b) { return a.name < b.name; });
  }
  std::vector<std::string> commits;
  for (const auto& c : calls) {
    for (size_t at = 0;;) {
      const size_t next = c.commit.find(", then ", at);
      std::string commit = c.commit.substr(at, next == std::string::npos ? std::string::npos : next - at);
      if (commits.empty() || commits.back() != commit) commits.push_back(std::move(commit));
      if (next == std::string::npos) break;
      at = next + 7;
    }
  }
  s.commit = fmt::format("{}", fmt::join(commits, ", then "));
  s.started = calls.front().started;
  s.wall_s = 0;
  s.commands.clear();
  for (const auto& c : calls) {
    s.wall_s += c.wall_s;
    s.commands.insert(s.commands.end(), c.commands.begin(), c.commands.end());
  }
  s.calls = std::move(calls);
  s.derived = "derived.json";
  LAW_RETURN_IF_ERROR(WriteSummaryFile((dest / "summary.json").string(), s));

  const fs::path aside = pack.string() + ".old";
  fs::remove_all(aside, ec);
  if (fs::exists(pack)) {
    fs::rename(pack, aside, ec);
    if (ec) return Status::IoError("{}: cannot move aside: {}", pack.string(), ec.message());
  }
  fs::rename(dest, pack, ec);
  if (ec) {
    std::error_code back;
    if (fs::exists(aside)) fs::rename(aside, pack, back);
    return Status::IoError("{}: cannot move to {}: {}", dest.string(), pack.string(), ec.message());
  }
  cleanup.keep = true;
  fs::remove_all(aside, ec);
  return Status::Ok();
}

}  // namespace law::tools::experiment
