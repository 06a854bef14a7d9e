// Reading and validating an experiment (tools/experiment.h).
#include "tools/experiment.h"

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <sstream>
#include <tuple>

#include "common/core/fileio.h"
#include "common/monitor/metrics_log.h"
#include "tools/experiment_summary.h"
#include "tools/json_fields.h"

namespace law::tools::experiment {
namespace {

namespace fs = std::filesystem;
using core::Result;
using core::Status;
using json = nlohmann::json;

// A bool written as true/false or 0/1.
Result<bool> GetFlag(const json& obj, const At& at, const std::string& key) {
  LAW_ASSIGN_OR_RETURN(const json* v, Get(obj, at, key, true));
  if (v->is_boolean()) return v->get<bool>();
  if (v->is_number()) return v->get<double>() != 0;
  return WrongType(at.Field(key), "a bool", *v);
}

Result<Outcome> ParseOutcome(const json& e, const At& at, bool with_positions) {
  if (!e.is_object()) return WrongType(at, "an object", e);
  Outcome o;
  LAW_ASSIGN_OR_RETURN(const json* id, Get(e, at, "episode_id", true));
  if (id->is_string())
    o.episode_id = id->get<std::string>();
  else if (id->is_number_integer())
    o.episode_id = std::to_string(id->get<int64_t>());
  else
    return WrongType(at.Field("episode_id"), "a string", *id);
  o.error = e.contains("error");
  if (auto s = e.find("stopped"); s != e.end() && s->is_boolean()) o.stopped = s->get<bool>();
  LAW_ASSIGN_OR_RETURN(const json* m, Get(e, at, "metrics", true));
  const At mat = at.Field("metrics");
  if (!m->is_object()) return WrongType(mat, "an object", *m);
  auto number = [&](const char* key, float* out, bool null_is_inf) -> Status {
    auto it = m->find(key);
    if (it == m->end()) return Status::InvalidArgument("{}: {}: missing field '{}'", at.file, mat.path, key);
    if (it->is_null() && null_is_inf) {
      *out = INFINITY;
      return Status::Ok();
    }
    if (!it->is_number()) return WrongType(mat.Field(key), "a number", *it);
    *out = it->get<float>();
    return Status::Ok();
  };
  LAW_RETURN_IF_ERROR(number("tl", &o.m.tl, false));
  LAW_RETURN_IF_ERROR(number("ne", &o.m.ne, true));
  LAW_RETURN_IF_ERROR(number("spl", &o.m.spl, false));
  LAW_RETURN_IF_ERROR(number("ndtw", &o.m.ndtw, false));
  LAW_RETURN_IF_ERROR(number("sdtw", &o.m.sdtw, false));
  LAW_RETURN_IF_ERROR(number("wa", &o.m.wa, false));
  // Where the episode ended against the route: in results written since they were
  // added; absent or null reads as NaN (not measured).
  for (auto [key, out] : {std::pair{"route_distance", &o.m.route_distance}, {"route_progress", &o.m.route_progress}}) {
    auto it = m->find(key);
    if (it == m->end() || it->is_null()) continue;
    if (!it->is_number()) return WrongType(mat.Field(key), "a number", *it);
    *out = it->get<float>();
  }
  LAW_ASSIGN_OR_RETURN(o.m.os, GetFlag(*m, mat, "os"));
  LAW_ASSIGN_OR_RETURN(o.m.success, GetFlag(*m, mat, "success"));
  if (with_positions && e.contains("path_mm")) {
    // A pack's path: the first point, then each point's difference from the one before, in mm.
    LAW_ASSIGN_OR_RETURN(const json* path, GetArray(e, at, "path_mm", true));
    if (path->size() % 3 != 0 || path->empty())
      return Status::InvalidArgument("{}: {}: {} numbers, not a non-empty list of x y z", at.file,
                                     at.Field("path_mm").path, path->size());
    int64_t c[3] = {0, 0, 0};
    for (size_t i = 0; i < path->size(); ++i) {
      const json& v = (*path)[i];
      if (!v.is_number_integer()) return WrongType(at.Field("path_mm").Index(i), "an integer (mm)", v);
      c[i % 3] += v.get<int64_t>();
      if (i % 3 == 2) o.positions.emplace_back(c[0] / 1000.0f, c[1] / 1000.0f, c[2] / 1000.0f);
    }
    o.path = true;
  } else if (with_positions) {
    LAW_ASSIGN_OR_RETURN(const json* pos, GetArray(e, at, "positions", true));
    for (size_t i = 0; i < pos->size(); ++i) {
      const json& p = (*pos)[i];
      if (!p.is_array() || p.size() != 3 || !p[0].is_number() || !p[1].is_number() || !p[2].is_number())
        return WrongType(at.Field("positions").Index(i), "[x, y, z]", p);
      o.positions.emplace_back(p[0].get<float>(), p[1].get<float>(), p[2].get<float>());
    }
  }
  return o;
}

std::string Resolve(const std::string& base, const std::string& path) {
  if (path.empty() || fs::path(path).is_absolute()) return path;
  return (fs::path(base) / path).lexically_normal().string();
}

// The lines of a JSON-lines file, or none when it does not exist.
Result<std::vector<json>> ReadLinesIfPresent(const std::string& path) {
  if (!fs::is_regular_file(path)) return std::vector<json>{};
  return monitor::ReadJsonLines(path);
}

double NumberOr(const json& j, std::initializer_list<const char*> keys, double dflt = NAN) {
  for (const char* k : keys)
    if (auto it = j.find(k); it != j.end() && it->is_number()) return it->get<double>();
  return dflt;
}

// Means over the collect-phase lines from the first that received something
// (the lines before are the service starting up, not the rate it sustains).
Throughput FromMetrics(const std::vector<json>& lines, const std::string& path) {
  Throughput t;
  t.source = path;
  double eps = 0, steps = 0;
  int n_eps = 0, n_steps = 0;
  bool started = false;
  for (const auto& j : lines) {
    const double stored = NumberOr(j, {"stored"});
    if (std::isfinite(stored)) t.stored = static_cast<int64_t>(stored);
    auto phase = j.find("phase");
    if (phase != j.end() && !(phase->is_string() && phase->get<std::string>() == "collect")) continue;
    const double e = NumberOr(j, {"ingest_trajectories_per_s", "episodes_per_s", "trajectories_per_s"});
    const double s = NumberOr(j, {"ingest_steps_per_s", "steps_per_s"});
    started |= (e > 0) || (s > 0);
    if (!started) continue;
    if (std::isfinite(e)) {
      eps += e;
      ++n_eps;
    }
    if (std::isfinite(s)) {
      steps += s;
      ++n_steps;
    }
    ++t.samples;
  }
  if (n_eps) t.episodes_per_s = eps / n_eps;
  if (n_steps) t.steps_per_s = steps / n_steps;
  return t;
}

// `law train` writes no metrics file; its train log has each iteration's
// collected episodes and collection time.
Throughput FromTrainLog(const std::vector<json>& lines, const std::string& path) {
  Throughput t;
  double collected = 0, seconds = 0;
  for (const auto& j : lines) {
    const double c = NumberOr(j, {"collected"}), s = NumberOr(j, {"collect_seconds"});
    if (std::isfinite(c) && std::isfinite(s)) {
      collected += c;
      seconds += s;
      ++t.samples;
    }
    const double d = NumberOr(j, {"dataset"});
    if (std::isfinite(d)) t.stored = static_cast<int64_t>(d);
  }
  if (t.samples > 0 && seconds > 0) {
    t.source = path;
    t.episodes_per_s = collected / seconds;
  }
  return t;
}

// `metrics`: the metrics file summary.json names (empty: look in the run dir).
Status LoadRunLogs(Run& run, const std::string& metrics) {
  const std::string log = (fs::path(run.run_dir) / "train_log.jsonl").string();
  LAW_ASSIGN_OR_RETURN(std::vector<json> train, ReadLinesIfPresent(log));
  if (fs::is_regular_file(log)) run.train_log = log;
  for (const auto& j : train) {
    const double it = NumberOr(j, {"iteration"}), loss = NumberOr(j, {"loss"});
    if (std::isfinite(it) && std::isfinite(loss)) run.train.push_back({static_cast<int64_t>(it), loss});
    const double c = NumberOr(j, {"collect_seconds"}), t = NumberOr(j, {"train_seconds"});
    if (!std::isfinite(c) || !std::isfinite(t)) continue;
    run.time.logged = true;
    run.time.collect += c;
    run.time.train += t;
    run.time.wait += NumberOr(j, {"drain_seconds"}, 0);
    run.time.checkpoint += NumberOr(j, {"checkpoint_seconds"}, 0);
  }
  std::vector<std::string> candidates = {metrics};
  if (metrics.empty()) candidates = {"metrics.jsonl", "metrics/learner.jsonl"};
  for (const auto& name : candidates) {
    const std::string path = (fs::path(run.run_dir) / name).string();
    if (!fs::is_regular_file(path)) continue;
    LAW_ASSIGN_OR_RETURN(std::vector<json> lines, monitor::ReadJsonLines(path));
    run.throughput = FromMetrics(lines, path);
    return Status::Ok();
  }
  run.throughput = FromTrainLog(train, log);
  return Status::Ok();
}

Result<SplitStats> LoadStats(const std::string& path, const std::string& named_by) {
  LAW_ASSIGN_OR_RETURN(json j, ParseJsonFile(path, named_by));
  const At at{path, ""};
  SplitStats s;
  s.path = path;
  LAW_ASSIGN_OR_RETURN(s.episodes, GetInt(j, at, "episodes", true));
  LAW_ASSIGN_OR_RETURN(s.geodesic_mean, GetNumber(j, at, "geodesic_mean", false));
  LAW_ASSIGN_OR_RETURN(s.ndtw_below_08, GetInt(j, at, "ndtw_below_0_8", false, -1));
  LAW_ASSIGN_OR_RETURN(const json* hist, GetArray(j, at, "ndtw_shortest_step_histogram", false));
  if (hist) {
    s.ndtw_counted = 0;
    for (const auto& b : *hist) {
      if (!b.is_number_integer()) return WrongType(at.Field("ndtw_shortest_step_histogram"), "integers", *hist);
      s.ndtw_counted += b.get<int64_t>();
    }
  }
  return s;
}

Result<Dataset> LoadDataset(const Summary::DatasetEntry& d, const At& at, const std::string& base) {
  Dataset ds;
  ds.name = d.name;
  ds.dir = Resolve(base, d.dir);
  if (!fs::is_directory(ds.dir))
    return Status::NotFound("{}: {}.dir: '{}' is not a directory", at.file, at.path, ds.dir);
  ds.data_dir = d.data_dir.empty() ? ds.dir : Resolve(base, d.data_dir);
  ds.pretrain_wall_s = d.pretrain_wall_s;
  ds.gen_command = d.gen_command;
  ds.description = d.description;
  ds.oracle_stop_radius = d.oracle_stop_radius;
  ds.oracle_lookahead = d.oracle_lookahead;
  std::string lower = ds.name;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  ds.r2r_like = d.r2r_like.value_or(lower.find("r2r") != std::string::npos);
  for (const auto& [split, path] : d.stats) {
    LAW_ASSIGN_OR_RETURN(ds.stats[split],
                         LoadStats(Resolve(base, path), at.file + " " + at.Field("stats").Field(split).path));
  }
  for (size_t i = 0; i < d.oracles.size(); ++i) {
    const auto& o = d.oracles[i];
    const std::string path = Resolve(base, o.results);
    if (!fs::is_regular_file(path))
      return Status::NotFound("{}: no such file (named by {} {}.results)", path, at.file,
                              at.Field("oracles").Index(i).path);
    OracleResults r;
    r.oracle = o.oracle;
    r.split = o.split;
    LAW_ASSIGN_OR_RETURN(r.results, LoadResults(path));
    ds.oracles.push_back(std::move(r));
  }
  return ds;
}

// A run's list of evals, each of `split` when the list's owner gives one;
// unique per (split, iteration).
Result<std::vector<Eval>> LoadEvals(const std::vector<Summary::EvalEntry>& evals, const At& at, const std::string& base,
                                    const std::string& run_name, const std::string& split) {
  std::vector<Eval> out;
  std::set<std::pair<std::string, int64_t>> seen;
  for (size_t i = 0; i < evals.size(); ++i) {
    const At eat = at.Index(i);
    Eval ev;
    ev.checkpoint = evals[i].checkpoint;
    ev.iteration = evals[i].iteration;
    ev.split = split.empty() ? evals[i].split : split;
    if (!seen.insert({ev.split, ev.iteration}).second)
      return Status::InvalidArgument("{}: {}: run '{}' has two evals of iteration {} on {}", at.file, eat.path,
                                     run_name, ev.iteration, ev.split);
    const std::string path = Resolve(base, evals[i].results);
    if (!fs::is_regular_file(path))
      return Status::NotFound("{}: no such file (named by {} {}.results)", path, at.file, eat.path);
    LAW_ASSIGN_OR_RETURN(ev.results, LoadResults(path));
    out.push_back(std::move(ev));
  }
  return out;
}

Result<Run> LoadRun(const Summary::RunEntry& r, const At& at, const std::string& base) {
  Run run;
  run.name = r.name;
  run.dataset = r.dataset;
  run.supervision = r.supervision;
  run.seed = static_cast<int>(r.seed);
  run.run_dir = Resolve(base, r.run_dir);
  if (!fs::is_directory(run.run_dir))
    return Status::NotFound("{}: {}.run_dir: '{}' is not a directory", at.file, at.path, run.run_dir);
  run.wall_s = r.wall_s;
  run.time.eval = r.eval_wall_s;
  if (r.evals.empty())
    return Status::InvalidArgument("{}: {}.evals: run '{}' has no evals (every run needs at least one)", at.file,
                                   at.path, run.name);
  LAW_ASSIGN_OR_RETURN(run.evals, LoadEvals(r.evals, at.Field("evals"), base, run.name, ""));
  if (r.selection) {
    const At sat = at.Field("selection");
    run.selection_split = r.selection->split;
    run.selection_episodes = static_cast<int>(r.selection->episodes);
    LAW_ASSIGN_OR_RETURN(run.selection,
                         LoadEvals(r.selection->evals, sat.Field("evals"), base, run.name, run.selection_split));
    run.selected_iteration = r.selection->selected_iteration;
    if (run.selected_iteration >= 0 && std::none_of(run.evals.begin(), run.evals.end(), [&](const Eval& e) {
          return e.iteration == run.selected_iteration;
        }))
      return Status::InvalidArgument("{}: {}.selected_iteration: run '{}' has no eval of iteration {}", at.file,
                                     sat.path, run.name, run.selected_iteration);
  }
  std::string metrics = r.metrics;
  if (!metrics.empty()) metrics = fs::path(Resolve(base, metrics)).lexically_relative(run.run_dir).string();
  LAW_RETURN_IF_ERROR(LoadRunLogs(run, metrics));
  return run;
}

}  // namespace

const Outcome* Results::Find(const std::string& episode_id) const {
  auto it = index.find(episode_id);
  return it == index.end() ? nullptr : &episodes[it->second];
}

int Results::errors() const {
  return static_cast<int>(std::count_if(episodes.begin(), episodes.end(), [](const Outcome& o) { return o.error; }));
}

Result<Results> LoadResults(const std::string& path, bool with_positions) {
  LAW_ASSIGN_OR_RETURN(json j, ParseJsonFile(path, ""));
  const At at{path, ""};
  LAW_ASSIGN_OR_RETURN(const json* eps, GetArray(j, at, "episodes", true));
  Results r;
  r.path = path;
  r.episodes.reserve(eps->size());
  for (size_t i = 0; i < eps->size(); ++i) {
    LAW_ASSIGN_OR_RETURN(Outcome o, ParseOutcome((*eps)[i], at.Field("episodes").Index(i), with_positions));
    if (!r.index.emplace(o.episode_id, r.episodes.size()).second)
      return Status::Corruption("{}: episodes[{}]: episode_id '{}' appears twice", path, i, o.episode_id);
    r.episodes.push_back(std::move(o));
  }
  return r;
}

const Dataset* Experiment::FindDataset(const std::string& name) const {
  for (const auto& d : datasets)
    if (d.name == name) return &d;
  return nullptr;
}

Result<Experiment> LoadExperiment(const std::string& summary_path) {
  LAW_ASSIGN_OR_RETURN(Summary s, ReadSummary(summary_path, "--summary"));
  Experiment x;
  x.summary_path = summary_path;
  const fs::path parent = fs::path(summary_path).parent_path();
  x.base_dir = parent.empty() ? fs::path(".").string() : parent.string();
  const At at{summary_path, ""};
  x.name = s.experiment;
  x.preset = s.preset;
  x.commit = s.commit;
  x.started = s.started;
  x.wall_s = s.wall_s;
  if (s.host_cores > 0) x.host = fmt::format("{} cores", s.host_cores);
  if (!s.host_cpu.empty()) x.host += (x.host.empty() ? "" : ", ") + s.host_cpu;
  x.commands = s.commands;
  if (!s.config.empty()) {
    x.config_path = Resolve(x.base_dir, s.config);
    if (!fs::is_regular_file(x.config_path))
      return Status::NotFound("{}: no such file (named by {} config)", x.config_path, summary_path);
    LAW_ASSIGN_OR_RETURN(x.config_text, core::ReadFile(x.config_path));
  }
  if (!s.derived.empty()) x.derived_path = Resolve(x.base_dir, s.derived);
  x.positions = s.positions;
  if (!s.preregistration.empty()) {
    LAW_ASSIGN_OR_RETURN(auto p, LoadPreregistration(Resolve(x.base_dir, s.preregistration)));
    x.preregistration = std::move(p);
  }
  if (!s.test_looks.empty()) {
    const std::string path = Resolve(x.base_dir, s.test_looks);
    LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(path));
    std::istringstream in(text);
    size_t line_no = 0;
    for (std::string line; std::getline(in, line);) {
      ++line_no;
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      const json l = json::parse(line, nullptr, /*allow_exceptions=*/false);
      const At la{path, fmt::format("line {}", line_no)};
      if (!l.is_object()) return Status::Corruption("{}: line {}: not a JSON object", path, line_no);
      Look k;
      LAW_ASSIGN_OR_RETURN(int64_t n, GetInt(l, la, "look", true));
      k.look = static_cast<int>(n);
      LAW_ASSIGN_OR_RETURN(k.run, GetString(l, la, "run", true));
      LAW_ASSIGN_OR_RETURN(k.checkpoint, GetString(l, la, "checkpoint", true));
      LAW_ASSIGN_OR_RETURN(k.iteration, GetInt(l, la, "iteration", true));
      LAW_ASSIGN_OR_RETURN(k.split, GetString(l, la, "split", true));
      LAW_ASSIGN_OR_RETURN(k.started, GetString(l, la, "started", true));
      LAW_ASSIGN_OR_RETURN(k.why, GetString(l, la, "why", true));
      LAW_ASSIGN_OR_RETURN(k.commit, GetString(l, la, "commit", true));
      LAW_ASSIGN_OR_RETURN(k.registered_commit, GetString(l, la, "registered_commit", true));
      LAW_ASSIGN_OR_RETURN(k.code_as_registered, GetFlag(l, la, "code_as_registered"));
      x.looks.push_back(std::move(k));
    }
  }
  if (s.datasets.empty()) return Status::InvalidArgument("{}: datasets: the experiment lists no dataset", summary_path);
  for (size_t i = 0; i < s.datasets.size(); ++i) {
    LAW_ASSIGN_OR_RETURN(Dataset d, LoadDataset(s.datasets[i], at.Field("datasets").Index(i), x.base_dir));
    if (x.FindDataset(d.name))
      return Status::InvalidArgument("{}: datasets[{}].name: '{}' is listed twice", summary_path, i, d.name);
    x.datasets.push_back(std::move(d));
  }
  std::set<std::tuple<std::string, std::string, int>> keys;
  for (size_t i = 0; i < s.runs.size(); ++i) {
    const At rat = at.Field("runs").Index(i);
    LAW_ASSIGN_OR_RETURN(Run r, LoadRun(s.runs[i], rat, x.base_dir));
    if (!x.FindDataset(r.dataset))
      return Status::InvalidArgument("{}: {}.dataset: '{}' is not one of the experiment's datasets", summary_path,
                                     rat.path, r.dataset);
    if (!keys.insert({r.dataset, r.supervision, r.seed}).second)
      return Status::InvalidArgument("{}: {}: a second run of {} with supervision {} and seed {}", summary_path,
                                     rat.path, r.dataset, r.supervision, r.seed);
    x.runs.push_back(std::move(r));
  }
  return x;
}

}  // namespace law::tools::experiment
