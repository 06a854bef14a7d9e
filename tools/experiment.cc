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

Result<Dataset> LoadDatasetEntry(const json& d, const At& at, const std::string& base) {
  if (!d.is_object()) return WrongType(at, "an object", d);
  Dataset ds;
  LAW_ASSIGN_OR_RETURN(ds.name, GetString(d, at, "name", true));
  LAW_ASSIGN_OR_RETURN(std::string dir, GetString(d, at, "dir", true));
  ds.dir = Resolve(base, dir);
  if (!fs::is_directory(ds.dir))
    return Status::NotFound("{}: {}.dir: '{}' is not a directory", at.file, at.path, ds.dir);
  LAW_ASSIGN_OR_RETURN(std::string data_dir, GetString(d, at, "data_dir", false));
  ds.data_dir = data_dir.empty() ? ds.dir : Resolve(base, data_dir);
  LAW_ASSIGN_OR_RETURN(ds.pretrain_wall_s, GetNumber(d, at, "pretrain_wall_s", false));
  LAW_ASSIGN_OR_RETURN(ds.gen_command, GetString(d, at, "gen_command", false));
  LAW_ASSIGN_OR_RETURN(ds.description, GetString(d, at, "description", false));
  LAW_ASSIGN_OR_RETURN(const json* oracle, Get(d, at, "oracle_settings", false));
  if (oracle) {
    if (!oracle->is_object()) return WrongType(at.Field("oracle_settings"), "an object", *oracle);
    LAW_ASSIGN_OR_RETURN(ds.oracle_stop_radius, GetNumber(*oracle, at.Field("oracle_settings"), "stop_radius", true));
    LAW_ASSIGN_OR_RETURN(ds.oracle_lookahead, GetNumber(*oracle, at.Field("oracle_settings"), "lookahead", true));
  }
  std::string lower = ds.name;
  std::transform(lower.begin(), lower.end(), lower.begin(), [](unsigned char c) { return std::tolower(c); });
  ds.r2r_like = lower.find("r2r") != std::string::npos;
  if (auto r = d.find("r2r_like"); r != d.end()) {
    if (!r->is_boolean()) return WrongType(at.Field("r2r_like"), "a bool", *r);
    ds.r2r_like = r->get<bool>();
  }
  LAW_ASSIGN_OR_RETURN(const json* stats, Get(d, at, "stats", false));
  if (stats) {
    if (!stats->is_object()) return WrongType(at.Field("stats"), "an object", *stats);
    for (const auto& [split, path] : stats->items()) {
      const At sat = at.Field("stats").Field(split);
      if (path.is_null()) continue;
      if (!path.is_string()) return WrongType(sat, "a path", path);
      LAW_ASSIGN_OR_RETURN(ds.stats[split],
                           LoadStats(Resolve(base, path.get<std::string>()), at.file + " " + sat.path));
    }
  }
  LAW_ASSIGN_OR_RETURN(const json* oracles, GetArray(d, at, "oracles", false));
  for (size_t i = 0; oracles && i < oracles->size(); ++i) {
    const json& o = (*oracles)[i];
    const At oat = at.Field("oracles").Index(i);
    if (!o.is_object()) return WrongType(oat, "an object", o);
    OracleResults r;
    LAW_ASSIGN_OR_RETURN(r.oracle, GetString(o, oat, "oracle", true));
    LAW_ASSIGN_OR_RETURN(r.split, GetString(o, oat, "split", true));
    LAW_ASSIGN_OR_RETURN(std::string results, GetString(o, oat, "results", true));
    const std::string path = Resolve(base, results);
    if (!fs::is_regular_file(path))
      return Status::NotFound("{}: no such file (named by {} {}.results)", path, at.file, oat.path);
    LAW_ASSIGN_OR_RETURN(r.results, LoadResults(path));
    ds.oracles.push_back(std::move(r));
  }
  return ds;
}

// A run's list of evals: each with an iteration, a split (`split`: the one
// every entry has, given by the list's owner) and a results file; unique per
// (split, iteration).
Result<std::vector<Eval>> LoadEvals(const json& evals, const At& at, const std::string& base,
                                    const std::string& run_name, const std::string& split) {
  std::vector<Eval> out;
  std::set<std::pair<std::string, int64_t>> seen;
  for (size_t i = 0; i < evals.size(); ++i) {
    const json& e = evals[i];
    const At eat = at.Index(i);
    if (!e.is_object()) return WrongType(eat, "an object", e);
    Eval ev;
    LAW_ASSIGN_OR_RETURN(ev.checkpoint, GetString(e, eat, "checkpoint", false));
    LAW_ASSIGN_OR_RETURN(ev.iteration, GetInt(e, eat, "iteration", true));
    if (split.empty()) {
      LAW_ASSIGN_OR_RETURN(ev.split, GetString(e, eat, "split", true));
    } else {
      ev.split = split;
    }
    if (!seen.insert({ev.split, ev.iteration}).second)
      return Status::InvalidArgument("{}: {}: run '{}' has two evals of iteration {} on {}", at.file, eat.path,
                                     run_name, ev.iteration, ev.split);
    LAW_ASSIGN_OR_RETURN(std::string results, GetString(e, eat, "results", true));
    const std::string path = Resolve(base, results);
    if (!fs::is_regular_file(path))
      return Status::NotFound("{}: no such file (named by {} {}.results)", path, at.file, eat.path);
    LAW_ASSIGN_OR_RETURN(ev.results, LoadResults(path));
    out.push_back(std::move(ev));
  }
  return out;
}

Result<Run> LoadRunEntry(const json& r, const At& at, const std::string& base) {
  if (!r.is_object()) return WrongType(at, "an object", r);
  Run run;
  LAW_ASSIGN_OR_RETURN(run.name, GetString(r, at, "name", true));
  LAW_ASSIGN_OR_RETURN(run.dataset, GetString(r, at, "dataset", true));
  LAW_ASSIGN_OR_RETURN(run.supervision, GetString(r, at, "supervision", true));
  LAW_ASSIGN_OR_RETURN(int64_t seed, GetInt(r, at, "seed", true));
  run.seed = static_cast<int>(seed);
  LAW_ASSIGN_OR_RETURN(std::string dir, GetString(r, at, "run_dir", true));
  run.run_dir = Resolve(base, dir);
  if (!fs::is_directory(run.run_dir))
    return Status::NotFound("{}: {}.run_dir: '{}' is not a directory", at.file, at.path, run.run_dir);
  LAW_ASSIGN_OR_RETURN(run.wall_s, GetNumber(r, at, "wall_s", false));
  LAW_ASSIGN_OR_RETURN(run.time.eval, GetNumber(r, at, "eval_wall_s", false));
  LAW_ASSIGN_OR_RETURN(const json* evals, GetArray(r, at, "evals", true));
  if (evals->empty())
    return Status::InvalidArgument("{}: {}.evals: run '{}' has no evals (every run needs at least one)", at.file,
                                   at.path, run.name);
  LAW_ASSIGN_OR_RETURN(run.evals, LoadEvals(*evals, at.Field("evals"), base, run.name, ""));
  LAW_ASSIGN_OR_RETURN(const json* sel, Get(r, at, "selection", false));
  if (sel) {
    const At sat = at.Field("selection");
    if (!sel->is_object()) return WrongType(sat, "an object", *sel);
    LAW_ASSIGN_OR_RETURN(run.selection_split, GetString(*sel, sat, "split", true));
    LAW_ASSIGN_OR_RETURN(int64_t n, GetInt(*sel, sat, "episodes", true));
    run.selection_episodes = static_cast<int>(n);
    LAW_ASSIGN_OR_RETURN(const json* sevals, GetArray(*sel, sat, "evals", true));
    LAW_ASSIGN_OR_RETURN(run.selection, LoadEvals(*sevals, sat.Field("evals"), base, run.name, run.selection_split));
    LAW_ASSIGN_OR_RETURN(run.selected_iteration, GetInt(*sel, sat, "selected_iteration", false, -1));
    if (run.selected_iteration >= 0 && std::none_of(run.evals.begin(), run.evals.end(), [&](const Eval& e) {
          return e.iteration == run.selected_iteration;
        }))
      return Status::InvalidArgument("{}: {}.selected_iteration: run '{}' has no eval of iteration {}", at.file,
                                     sat.path, run.name, run.selected_iteration);
  }
  LAW_ASSIGN_OR_RETURN(std::string metrics, GetString(r, at, "metrics", false));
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
  LAW_ASSIGN_OR_RETURN(json j, ParseJsonFile(summary_path, "--summary"));
  Experiment x;
  x.summary_path = summary_path;
  const fs::path parent = fs::path(summary_path).parent_path();
  x.base_dir = parent.empty() ? fs::path(".").string() : parent.string();
  const At at{summary_path, ""};
  LAW_ASSIGN_OR_RETURN(x.name, GetString(j, at, "experiment", false));
  LAW_ASSIGN_OR_RETURN(x.preset, GetString(j, at, "preset", false));
  LAW_ASSIGN_OR_RETURN(x.commit, GetString(j, at, "commit", false));
  LAW_ASSIGN_OR_RETURN(x.started, GetString(j, at, "started", false));
  LAW_ASSIGN_OR_RETURN(x.wall_s, GetNumber(j, at, "wall_s", false));
  LAW_ASSIGN_OR_RETURN(const json* host, Get(j, at, "host", false));
  if (host) {
    if (!host->is_object()) return WrongType(at.Field("host"), "an object", *host);
    LAW_ASSIGN_OR_RETURN(int64_t cores, GetInt(*host, at.Field("host"), "cores", false, -1));
    LAW_ASSIGN_OR_RETURN(std::string cpu, GetString(*host, at.Field("host"), "cpu", false));
    if (cores > 0) x.host = fmt::format("{} cores", cores);
    if (!cpu.empty()) x.host += (x.host.empty() ? "" : ", ") + cpu;
  }
  LAW_ASSIGN_OR_RETURN(const json* commands, GetArray(j, at, "commands", false));
  for (size_t i = 0; commands && i < commands->size(); ++i) {
    if (!(*commands)[i].is_string()) return WrongType(at.Field("commands").Index(i), "a string", (*commands)[i]);
    x.commands.push_back((*commands)[i].get<std::string>());
  }
  LAW_ASSIGN_OR_RETURN(std::string config, GetString(j, at, "config", false));
  if (!config.empty()) {
    x.config_path = Resolve(x.base_dir, config);
    if (!fs::is_regular_file(x.config_path))
      return Status::NotFound("{}: no such file (named by {} config)", x.config_path, summary_path);
    LAW_ASSIGN_OR_RETURN(x.config_text, core::ReadFile(x.config_path));
  }

  LAW_ASSIGN_OR_RETURN(std::string derived, GetString(j, at, "derived", false));
  if (!derived.empty()) x.derived_path = Resolve(x.base_dir, derived);
  LAW_ASSIGN_OR_RETURN(x.positions, GetString(j, at, "positions", false));
  LAW_ASSIGN_OR_RETURN(std::string prereg, GetString(j, at, "preregistration", false));
  if (!prereg.empty()) {
    LAW_ASSIGN_OR_RETURN(auto p, LoadPreregistration(Resolve(x.base_dir, prereg)));
    x.preregistration = std::move(p);
  }
  LAW_ASSIGN_OR_RETURN(std::string looks, GetString(j, at, "test_looks", false));
  if (!looks.empty()) {
    const std::string path = Resolve(x.base_dir, looks);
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
  LAW_ASSIGN_OR_RETURN(const json* datasets, GetArray(j, at, "datasets", true));
  if (datasets->empty()) return Status::InvalidArgument("{}: datasets: the experiment lists no dataset", summary_path);
  for (size_t i = 0; i < datasets->size(); ++i) {
    LAW_ASSIGN_OR_RETURN(Dataset d, LoadDatasetEntry((*datasets)[i], at.Field("datasets").Index(i), x.base_dir));
    if (x.FindDataset(d.name))
      return Status::InvalidArgument("{}: datasets[{}].name: '{}' is listed twice", summary_path, i, d.name);
    x.datasets.push_back(std::move(d));
  }
  LAW_ASSIGN_OR_RETURN(const json* runs, GetArray(j, at, "runs", true));
  std::set<std::tuple<std::string, std::string, int>> keys;
  for (size_t i = 0; i < runs->size(); ++i) {
    const At rat = at.Field("runs").Index(i);
    LAW_ASSIGN_OR_RETURN(Run r, LoadRunEntry((*runs)[i], rat, x.base_dir));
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
