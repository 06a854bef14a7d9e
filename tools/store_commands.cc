// `law store stats` and `law store list`: what a run's trajectory store holds,
// read-only (a torn tail or damaged records are reported, not cut).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <numeric>
#include <optional>
#include <set>

#include "common/config/train_config.h"
#include "common/core/text.h"
#include "common/eval/evaluator.h"
#include "common/store/trajectory.h"
#include "common/store/trajectory_store.h"
#include "learner/prefetch.h"
#include "learner/trainer.h"
#include "tools/commands.h"

namespace law::tools {

core::Result<store::TrajectoryStore> OpenRunStore(const std::string& run_dir, std::vector<store::TrajectoryKey>* keys) {
  const std::string path = (std::filesystem::path(run_dir) / "trajectories.log").string();
  if (!std::filesystem::exists(path))
    return core::Status::NotFound("{}: no trajectory store (is '{}' a run directory?)", path, run_dir);
  return store::TrajectoryStore::OpenReadOnly(path, keys);
}
namespace {

using core::Status;

struct StoreArgs {
  std::string run_dir;
  bool json = false;
  bool labels = false;  // list: each record's oracle labels too
};

// The records training cannot use (common/store/record_contract.h CheckRecord against the
// run's RUN/config.yaml): their indices with why, in store order. nullopt
// without a config.yaml to check against.
core::Result<std::optional<std::vector<std::pair<size_t, std::string>>>> Unusable(const std::string& run_dir,
                                                                                  const store::TrajectoryStore& s) {
  const auto dir = std::filesystem::path(run_dir);
  using Found = std::optional<std::vector<std::pair<size_t, std::string>>>;
  if (!std::filesystem::exists(dir / "config.yaml")) return Found();
  LAW_ASSIGN_OR_RETURN(auto cfg, config::TrainConfig::FromFile((dir / "config.yaml").string()));
  const store::RecordContract contract = learner::TrainingContract(cfg);
  std::vector<std::pair<size_t, std::string>> out;
  for (size_t i = 0; i < s.size(); ++i) {
    learner::SkippedRecord why;
    LAW_ASSIGN_OR_RETURN(auto e, learner::LoadEpisode(s, i, contract, &why));
    if (!e) out.emplace_back(i, why.why);
  }
  return Found(std::move(out));
}

Status RunStats(const StoreArgs& a) {
  std::vector<store::TrajectoryKey> keys;
  LAW_ASSIGN_OR_RETURN(auto s, OpenRunStore(a.run_dir, &keys));
  const uint64_t bytes = s.bytes();
  const store::StoreScan scan = s.scan();
  LAW_ASSIGN_OR_RETURN(auto unusable, Unusable(a.run_dir, s));
  std::set<store::TrajectoryKey> distinct(keys.begin(), keys.end());
  std::map<uint32_t, int> per_actor;
  std::map<uint64_t, int> per_version;
  std::map<int, int> per_iteration;
  for (const auto& k : keys) {
    per_actor[k.actor_id]++;
    per_version[k.policy_version]++;
    per_iteration[k.dagger_iteration]++;
  }
  nlohmann::json j{{"trajectories", keys.size()},
                   {"distinct_keys", distinct.size()},
                   {"duplicates", keys.size() - distinct.size()},
                   {"bytes", bytes},
                   {"torn_tail_bytes", scan.torn_tail_bytes},
                   {"damaged_records", scan.damaged_records},
                   {"damaged_bytes", scan.damaged_bytes},
                   {"lost_acked_bytes", scan.lost_acked_bytes}};
  // Records training leaves out: counted (null when the run has no config.yaml to check them against).
  j["unusable_records"] = unusable ? nlohmann::json(unusable->size()) : nlohmann::json(nullptr);
  if (unusable) {
    nlohmann::json first = nlohmann::json::array();
    for (size_t i = 0; i < std::min<size_t>(10, unusable->size()); ++i)
      first.push_back({{"index", (*unusable)[i].first}, {"why", core::Printable((*unusable)[i].second, 300)}});
    j["unusable_first"] = first;
  }
  auto counts = [](const auto& m) {
    nlohmann::json o = nlohmann::json::object();
    for (const auto& [k, v] : m) o[std::to_string(k)] = v;
    return o;
  };
  j["per_actor"] = counts(per_actor);
  j["per_policy_version"] = counts(per_version);
  j["per_iteration"] = counts(per_iteration);
  if (a.json) {
    std::printf("%s\n", j.dump().c_str());
    return Status::Ok();
  }
  std::printf("trajectories   %zu (%zu distinct (actor, run, seq) keys, %zu duplicates)\nbytes          %llu\n",
              keys.size(), distinct.size(), keys.size() - distinct.size(), static_cast<unsigned long long>(bytes));
  std::printf("torn tail      %s\n",
              scan.torn_tail_bytes
                  ? fmt::format("{} bytes (cut when the learner opens the store)", scan.torn_tail_bytes).c_str()
                  : "none");
  std::printf("damaged        %s\n",
              scan.damaged_records
                  ? fmt::format("{} record(s), {} bytes (skipped)", scan.damaged_records, scan.damaged_bytes).c_str()
                  : "none");
  if (scan.lost_acked_bytes)
    std::printf("lost           %llu acknowledged bytes beyond the file's end\n",
                static_cast<unsigned long long>(scan.lost_acked_bytes));
  if (!unusable)
    std::printf("unusable       not checked (no config.yaml in the run directory)\n");
  else if (unusable->empty())
    std::printf("unusable       none (every record passes the training contract)\n");
  else
    std::printf("unusable       %zu record(s) training leaves out, the first: record %zu: %s\n", unusable->size(),
                unusable->front().first, core::Printable(unusable->front().second, 300).c_str());
  auto print = [](const char* name, const nlohmann::json& o) {
    std::printf("%-14s", name);
    for (auto it = o.begin(); it != o.end(); ++it) std::printf(" %s:%d", it.key().c_str(), it.value().get<int>());
    std::printf("\n");
  };
  print("per actor", j["per_actor"]);
  print("per version", j["per_policy_version"]);
  print("per iteration", j["per_iteration"]);
  return Status::Ok();
}

Status RunList(const StoreArgs& a) {
  std::vector<store::TrajectoryKey> keys;
  LAW_ASSIGN_OR_RETURN(auto s, OpenRunStore(a.run_dir, &keys));
  std::printf("# index iteration actor run seq policy_version episode_id%s\n",
              a.labels ? " labels (S stop, F forward, L left, R right; lower case: the action taken differs)" : "");
  for (size_t i = 0; i < keys.size(); ++i) {
    const auto& k = keys[i];
    std::string labels;
    if (a.labels) {
      LAW_ASSIGN_OR_RETURN(std::string bytes, s.Read(i));
      LAW_ASSIGN_OR_RETURN(auto r, store::DecodeTrajectory(bytes, fmt::format("record {}", i)));
      labels = " ";
      for (const auto& st : r.steps) {
        const char c = "SFLR"[st.oracle_action];
        labels += st.taken_action == st.oracle_action ? c : static_cast<char>(c + 32);
      }
    }
    std::printf("%zu %d %u %016llx %llu %llu %s%s\n", i, k.dagger_iteration, k.actor_id,
                static_cast<unsigned long long>(k.run_id), static_cast<unsigned long long>(k.seq),
                static_cast<unsigned long long>(k.policy_version), k.episode_id.c_str(), labels.c_str());
  }
  return Status::Ok();
}

struct LabelArgs {
  std::string run_dir, dataset, split = "train", scenes;
  bool json = false, by_iteration = false;
};

// Per supervision (the records' oracle): how its labels look, from the store.
// With --dataset, where each episode's first STOP label falls: the geodesic
// distance from that step's pose to the episode's goal.
Status RunLabels(const LabelArgs& a) {
  LAW_ASSIGN_OR_RETURN(auto s, OpenRunStore(a.run_dir));
  std::optional<eval::SplitWorlds> split;
  std::map<std::string, const episodes::Episode*> by_id;
  if (!a.dataset.empty()) {
    LAW_ASSIGN_OR_RETURN(auto sw, eval::OpenSplit(a.dataset, a.split, a.scenes));
    split = std::move(sw);
    for (const auto& e : split->split.data.episodes) by_id[e.episode_id] = &e;
  }
  struct Sums {
    uint64_t episodes = 0, steps = 0, inflections = 0, stop_labels = 0, stopped = 0, success = 0, no_stop = 0;
    uint64_t turn_backs = 0;           // labels that turn back the way the step before turned (LEFT after RIGHT, ...)
    std::vector<double> stop_to_goal;  // geodesic, metres, at the first STOP label
  };
  std::map<std::string, Sums> per;
  for (size_t i = 0; i < s.size(); ++i) {
    LAW_ASSIGN_OR_RETURN(std::string bytes, s.Read(i));
    LAW_ASSIGN_OR_RETURN(auto r,
                         store::DecodeTrajectory(bytes, fmt::format("{}/trajectories.log: record {}", a.run_dir, i)));
    Sums& m = per[a.by_iteration ? fmt::format("{} it {}", r.oracle, r.dagger_iteration) : r.oracle];
    ++m.episodes;
    m.steps += r.steps.size();
    m.stopped += r.stopped;
    m.success += r.success;
    int first_stop = -1;
    for (size_t t = 0; t < r.steps.size(); ++t) {
      const int l = r.steps[t].oracle_action;
      m.inflections += t == 0 || l != r.steps[t - 1].oracle_action;
      if (t > 0) {
        const int before = r.steps[t - 1].taken_action;
        m.turn_backs += (before == 2 && l == 3) || (before == 3 && l == 2);
      }
      if (l == 0) {
        ++m.stop_labels;
        if (first_stop < 0) first_stop = static_cast<int>(t);
      }
    }
    if (first_stop < 0) ++m.no_stop;
    auto ep = by_id.find(r.episode_id);
    if (first_stop >= 0 && ep != by_id.end()) {
      LAW_ASSIGN_OR_RETURN(auto world, split->worlds->Get(ep->second->scene_id));
      const float g = world->navmesh().GeodesicDistance(r.steps[first_stop].pose.position, ep->second->goal());
      if (std::isfinite(g)) m.stop_to_goal.push_back(g);
    }
  }
  nlohmann::json j = nlohmann::json::object();
  for (auto& [oracle, m] : per) {
    auto& d = m.stop_to_goal;
    std::sort(d.begin(), d.end());
    const double n = static_cast<double>(std::max<uint64_t>(1, m.episodes));
    j[oracle] = {{"episodes", m.episodes},
                 {"steps_per_episode", m.steps / n},
                 {"inflections_per_episode", m.inflections / n},
                 {"inflections_per_step", m.steps ? static_cast<double>(m.inflections) / m.steps : 0.0},
                 {"stop_labels_per_episode", m.stop_labels / n},
                 {"turn_backs_per_episode", m.turn_backs / n},
                 {"episodes_without_a_stop_label", m.no_stop},
                 {"stopped", m.stopped / n},
                 {"success", m.success / n},
                 {"stop_to_goal_measured", d.size()}};
    // Not measured (no --dataset, or no episode with a STOP label): null, not 0.
    j[oracle]["stop_to_goal_mean"] =
        d.empty() ? nlohmann::json() : nlohmann::json(std::accumulate(d.begin(), d.end(), 0.0) / d.size());
    j[oracle]["stop_to_goal_p90"] = d.empty() ? nlohmann::json() : nlohmann::json(d[d.size() * 9 / 10]);
  }
  if (a.json) {
    std::printf("%s\n", j.dump().c_str());
    return Status::Ok();
  }
  std::printf("%-18s %8s %8s %10s %8s %10s %8s %8s %8s %10s %10s\n", "oracle", "episodes", "steps", "inflect/ep",
              "stops/ep", "turnback/ep", "no-stop", "stopped", "success", "stop->goal", "p90");
  auto metres = [](const nlohmann::json& v) {
    return v.is_null() ? std::string("-") : fmt::format("{:.2f}", v.get<double>());
  };
  for (auto it = j.begin(); it != j.end(); ++it) {
    const auto& v = it.value();
    std::printf("%-18s %8llu %8.1f %10.2f %8.2f %10.2f %8llu %8.3f %8.3f %10s %10s\n", it.key().c_str(),
                v["episodes"].get<unsigned long long>(), v["steps_per_episode"].get<double>(),
                v["inflections_per_episode"].get<double>(), v["stop_labels_per_episode"].get<double>(),
                v["turn_backs_per_episode"].get<double>(), v["episodes_without_a_stop_label"].get<unsigned long long>(),
                v["stopped"].get<double>(), v["success"].get<double>(), metres(v["stop_to_goal_mean"]).c_str(),
                metres(v["stop_to_goal_p90"]).c_str());
  }
  if (a.dataset.empty()) std::printf("(stop->goal: where the first STOP label falls, with --dataset)\n");
  return Status::Ok();
}

}  // namespace

void RegisterStoreCommands(CLI::App& app) {
  auto* store = app.add_subcommand("store", "inspect a run's trajectory store (read-only)");
  store->require_subcommand(1);
  auto sa = std::make_shared<StoreArgs>();
  auto* stats = store->add_subcommand("stats", "counts: trajectories, keys, duplicates, per actor/version/iteration");
  stats->add_option("--run-dir", sa->run_dir, "run directory")->required();
  stats->add_flag("--json", sa->json, "one JSON object");
  stats->callback([sa] { Finish(RunStats(*sa)); });
  auto la = std::make_shared<StoreArgs>();
  auto* list = store->add_subcommand("list", "one line per stored trajectory: its key and episode");
  list->add_option("--run-dir", la->run_dir, "run directory")->required();
  list->add_flag("--labels", la->labels, "each record's oracle labels (one letter a step)");
  list->callback([la] { Finish(RunList(*la)); });
  auto lb = std::make_shared<LabelArgs>();
  auto* labels =
      store->add_subcommand("labels", "per supervision: steps, inflections, STOP labels and where they fall");
  labels->add_option("--run-dir", lb->run_dir, "run directory")->required();
  labels->add_option("--dataset", lb->dataset, "the run's dataset: measure the goal distance at each first STOP label");
  labels->add_option("--split", lb->split, "its split (default train)");
  labels->add_option("--scenes", lb->scenes, "scene directory (default DATASET/scenes)");
  labels->add_flag("--json", lb->json, "one JSON object");
  labels->add_flag("--by-iteration", lb->by_iteration, "one row per supervision and DAgger iteration");
  labels->callback([lb] { Finish(RunLabels(*lb)); });
}

}  // namespace law::tools
