// `law train` (DAgger in one process) and `law eval` (a checkpoint over a split).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>
#include <tuple>

#include "actor/policy_agent.h"
#include "actor/policy_eval.h"
#include "common/allocator/allocator.h"
#include "common/core/fileio.h"
#include "common/core/log.h"
#include "common/eval/evaluator.h"
#include "common/policy/policy.h"
#include "common/store/checkpoint.h"
#include "common/viz/topdown_map.h"
#include "tools/commands.h"
#include "tools/local_dagger.h"

namespace law::tools {
namespace {

using core::Status;
namespace fs = std::filesystem;

struct TrainArgs {
  std::string config, run_dir;
  bool resume = false;
  std::vector<std::string> overrides;
};

Status RunTrain(const TrainArgs& a) {
  LAW_ASSIGN_OR_RETURN(auto cfg, config::TrainConfig::FromFile(a.config, a.overrides));
  LocalRunOptions opt;
  opt.run_dir = a.run_dir;
  opt.resume = a.resume;
  core::Logger("train")->info("allocator: {}", allocator::Name());
  LAW_ASSIGN_OR_RETURN(auto sum, RunLocalDagger(cfg, opt));
  std::printf(
      "train: %d DAgger iterations done (this run started at %d), %zu episodes in the store; checkpoints in "
      "%s/checkpoints\n",
      sum.iterations_done, sum.start_iteration, sum.dataset, a.run_dir.c_str());
  return Status::Ok();
}

struct EvalArgs {
  std::string checkpoint, dataset, split, out, scenes, render_dir = "renders";
  int threads = 0;
  int render = 0;
  int envs = 16;
  int max_steps = 500;
  int first = 0;  // only the split's first N episodes (0: all)
  bool per_episode = false;
};

Status RenderEpisodes(const EvalArgs& a, const eval::SplitWorlds& split,
                      const std::vector<eval::EpisodeResult>& results) {
  const auto& d = split.split.data;
  std::error_code ec;
  fs::create_directories(a.render_dir, ec);
  if (ec) return Status::IoError("cannot create render directory '{}': {}", a.render_dir, ec.message());
  for (int i = 0; i < std::min<int>(a.render, static_cast<int>(results.size())); ++i) {
    const auto& ep = d.episodes[i];
    LAW_ASSIGN_OR_RETURN(auto world, split.worlds->Get(ep.scene_id));
    viz::MapOptions mo;
    mo.draw_navmesh = false;
    mo.side_panel_px = 360;
    viz::TopDownMap map(world->scene(), &world->navmesh(), mo);
    if (auto sp = world->navmesh().ShortestPath(ep.start_position, ep.goal()); sp.ok())
      map.DrawPath(*sp, {220, 40, 40}, 4);
    if (const auto* g = split.split.Gt(ep.episode_id)) map.DrawPath(g->locations, {40, 80, 230}, 4);
    map.DrawPath(results[i].positions, {30, 170, 60}, 3);
    map.DrawMarker(ep.goal(), {250, 160, 20}, 6);
    const auto& m = results[i].metrics;
    float y = map.DrawPanelText(10, "episode " + ep.episode_id, 16, {0, 0, 0});
    y = map.DrawPanelText(y, "blue reference, red shortest, green agent", 13, {60, 60, 60});
    y = map.DrawPanelText(y + 4,
                          fmt::format("success {} SPL {:.2f} nDTW {:.2f} WA {:.2f} NE {:.2f} m", m.success ? 1 : 0,
                                      m.spl, m.ndtw, m.wa, m.ne),
                          13, {0, 0, 0});
    map.DrawPanelText(y + 6, ep.instruction_text, 13, {0, 0, 0});
    LAW_RETURN_IF_ERROR(map.Save((fs::path(a.render_dir) / ("episode_" + ep.episode_id + ".png")).string()));
  }
  return Status::Ok();
}

Status RunEval(const EvalArgs& a) {
  LAW_ASSIGN_OR_RETURN(auto ckpt, store::LoadCheckpoint(a.checkpoint));
  LAW_ASSIGN_OR_RETURN(auto pcfg, policy::PolicyConfig::FromJson(ckpt.policy_config_json));
  LAW_ASSIGN_OR_RETURN(auto split, eval::OpenSplit(a.dataset, a.split, a.scenes));
  if (a.first > 0 && static_cast<size_t>(a.first) < split.split.data.episodes.size())
    split.split.data.episodes.resize(a.first);
  const int workers = a.threads > 0 ? a.threads : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  std::vector<eval::EpisodeResult> results;
  if (a.per_episode) {
    // One simulator and one policy per episode, episodes in parallel (the path
    // the batched evaluator replaced; kept as the benchmark's baseline).
    auto pool = actor::PolicyPool::Create(pcfg, ckpt.model, workers);
    if (!pool.ok()) return pool.status().WithContext(a.checkpoint);
    auto factory = [pool = *pool](const sim::World&, const episodes::Episode& ep, const episodes::GroundTruth*) {
      return pool->MakeAgent(ep);
    };
    eval::EvalOptions opt;
    opt.threads = workers;
    opt.max_steps = a.max_steps;
    LAW_ASSIGN_OR_RETURN(results, eval::RunSplit(split, factory, opt));
  } else {
    pcfg = pcfg.ForImport();  // the embeddings and encoders are part of the weights
    actor::PolicyEvalOptions opt;
    opt.envs = a.envs;
    opt.workers = workers;  // one batched loop per core, one compute thread each
    opt.max_steps = a.max_steps;
    policy::SetComputeThreads(1);
    auto make = [&]() -> core::Result<std::unique_ptr<policy::ActingPolicy>> {
      LAW_ASSIGN_OR_RETURN(auto p, policy::Policy::Create(pcfg, 0));
      LAW_RETURN_IF_ERROR(p->ImportWeights(ckpt.model).WithContext(a.checkpoint));
      return std::unique_ptr<policy::ActingPolicy>(std::move(p));
    };
    LAW_ASSIGN_OR_RETURN(results, actor::EvaluatePolicy(split, make, opt));
  }
  const auto summary = eval::Summarize(results);
  std::printf("%s (iteration %llu) on %s/%s: %zu episodes (%d errors)\n%s", a.checkpoint.c_str(),
              static_cast<unsigned long long>(ckpt.iteration), a.dataset.c_str(), a.split.c_str(), results.size(),
              summary.errors, eval::MetricsTable(summary.means).c_str());
  const auto ends = eval::CountNoStopEnds(results);
  std::printf("%s\n", eval::NoStopLine(ends).c_str());
  if (!a.out.empty()) {
    LAW_RETURN_IF_ERROR(eval::WriteResults(a.out, results, eval::NoStopSummary(ends)));
    std::printf("wrote %s\n", a.out.c_str());
  }
  if (a.render > 0) {
    LAW_RETURN_IF_ERROR(RenderEpisodes(a, split, results));
    std::printf("wrote %d episode maps to %s/\n", std::min<int>(a.render, static_cast<int>(results.size())),
                a.render_dir.c_str());
  }
  return Status::Ok();
}

// ---- law select-checkpoint: every checkpoint of a run on a split's first
// episodes (the ones already evaluated read back), the best by SR, then nDTW,
// then the later iteration: the experiment's checkpoint rule.
struct SelectArgs {
  std::string run_dir, dataset, split = "val_seen", out_dir, selected;
  int first = 800;
  int threads = 0;
};

Status RunSelect(const SelectArgs& a) {
  const std::string out_dir = a.out_dir.empty() ? a.run_dir + "/select" : a.out_dir;
  std::vector<std::string> ckpts;
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(a.run_dir + "/checkpoints", ec)) {
    const std::string name = f.path().filename().string();
    if (name.rfind("ckpt-", 0) == 0 && f.path().extension() == ".law") ckpts.push_back(f.path().string());
  }
  if (ec) return Status::NotFound("{}/checkpoints: {}", a.run_dir, ec.message());
  if (ckpts.empty()) return Status::NotFound("{}/checkpoints: no checkpoint", a.run_dir);
  std::sort(ckpts.begin(), ckpts.end());
  fs::create_directories(out_dir, ec);
  if (ec) return Status::IoError("cannot create '{}': {}", out_dir, ec.message());
  struct Score {
    int64_t sr = 0, ndtw = 0;  // in 1e-9
    int iteration = 0;
    bool operator<(const Score& o) const { return std::tie(sr, ndtw, iteration) < std::tie(o.sr, o.ndtw, o.iteration); }
  };
  std::optional<Score> best;
  std::string table;
  for (const auto& ckpt : ckpts) {
    const std::string stem = fs::path(ckpt).stem().string();  // ckpt-NNNNNN
    const std::string out = out_dir + "/" + stem + ".json";
    if (!fs::exists(out)) {
      EvalArgs e;
      e.checkpoint = ckpt;
      e.dataset = a.dataset;
      e.split = a.split;
      e.out = out;  // written atomically: it exists whole or not at all
      e.first = a.first;
      e.threads = a.threads;
      LAW_RETURN_IF_ERROR(RunEval(e));
    }
    LAW_ASSIGN_OR_RETURN(std::string text, core::ReadFile(out));
    const auto j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
    if (!j.is_object() || !j.contains("summary") || !j["summary"].contains("success") || !j["summary"].contains("ndtw"))
      return Status::Corruption("{}: no summary with success and ndtw (a law eval --out file)", out);
    const double sr = j["summary"]["success"].get<double>(), nd = j["summary"]["ndtw"].get<double>();
    const Score sc{std::llround(sr * 1e9), std::llround(nd * 1e9), std::stoi(stem.substr(5))};
    if (!best || *best < sc) best = sc;
    table += fmt::format("  {}  SR {:.3f}  nDTW {:.3f}\n", stem, sr, nd);
  }
  std::printf("%s on the first %d episodes of %s/%s:\n%schosen: ckpt-%06d (SR, then nDTW, then the later)\n",
              a.run_dir.c_str(), a.first, a.dataset.c_str(), a.split.c_str(), table.c_str(), best->iteration);
  if (!a.selected.empty()) LAW_RETURN_IF_ERROR(core::WriteFileAtomic(a.selected, fmt::format("{}\n", best->iteration)));
  return Status::Ok();
}

struct AverageArgs {
  std::vector<std::string> checkpoints;
  std::string out;
};

// The checkpoints' weights averaged (policy::AverageWeights) into a checkpoint that
// is otherwise the last one given (its iteration, config and optimizer state).
Status RunAverage(const AverageArgs& a) {
  std::vector<std::string> models;
  store::Checkpoint last;
  for (const auto& path : a.checkpoints) {
    LAW_ASSIGN_OR_RETURN(last, store::LoadCheckpoint(path));
    models.push_back(std::move(last.model));
  }
  auto avg = policy::AverageWeights(models);  // "weights i" = the i-th checkpoint given
  if (!avg.ok()) return avg.status().WithContext(fmt::format("averaging {} checkpoints", a.checkpoints.size()));
  last.model = std::move(*avg);
  LAW_RETURN_IF_ERROR(core::WriteFileAtomic(a.out, store::EncodeCheckpoint(last)));
  std::printf("wrote %s: the mean of %zu checkpoints' weights (iteration %llu's state otherwise)\n", a.out.c_str(),
              a.checkpoints.size(), static_cast<unsigned long long>(last.iteration));
  return Status::Ok();
}

}  // namespace

void RegisterTrainCommands(CLI::App& app) {
  auto ta = std::make_shared<TrainArgs>();
  auto* t = app.add_subcommand("train", "DAgger training in one process (in-process collectors)");
  t->add_option("--config", ta->config, "training config (YAML)")->required();
  t->add_option("--run-dir", ta->run_dir, "run directory: store, checkpoints, logs")->required();
  t->add_flag("--resume", ta->resume, "continue from the newest valid checkpoint in the run dir");
  t->add_option("--set", ta->overrides, "override a config key: section.key=value (repeatable)");
  t->callback([ta] { Finish(RunTrain(*ta)); });

  auto ea = std::make_shared<EvalArgs>();
  auto* e = app.add_subcommand("eval", "greedy policy of a checkpoint over a split, every metric");
  e->add_option("--checkpoint", ea->checkpoint, "checkpoint file (RUN/checkpoints/ckpt-NNNNNN.law)")->required();
  e->add_option("--dataset", ea->dataset, "dataset directory")->required();
  e->add_option("--split", ea->split, "split")->required();
  e->add_option("--out", ea->out, "results.json");
  e->add_option("--scenes", ea->scenes, "scene directory (default DATASET/scenes)");
  e->add_option("--threads", ea->threads, "workers (0 = all cores): batched loops, or per-episode agents");
  e->add_option("--envs", ea->envs, "episodes at once per worker, one batched policy step for all (default 16)");
  e->add_option("--max-steps", ea->max_steps, "steps an episode may take (VLN-CE: 500)");
  e->add_option("--first", ea->first, "only the split's first N episodes (0 = all)");
  e->add_flag("--per-episode", ea->per_episode,
              "one simulator and one policy per episode (the unbatched path, for comparison)");
  e->add_option("--render", ea->render, "top-down PNGs of the first N episodes");
  e->add_option("--render-dir", ea->render_dir, "where --render writes");
  e->callback([ea] { Finish(RunEval(*ea)); });

  auto sa = std::make_shared<SelectArgs>();
  auto* sc = app.add_subcommand("select-checkpoint",
                                "a run's checkpoint: every one on a split's first episodes, the best by SR, then "
                                "nDTW, then the later (results kept in --out-dir; those there are read, not rerun)");
  sc->add_option("--run-dir", sa->run_dir, "run directory (its checkpoints/)")->required();
  sc->add_option("--dataset", sa->dataset, "dataset directory")->required();
  sc->add_option("--split", sa->split, "the split that chooses (never the one reported)")->capture_default_str();
  sc->add_option("--first", sa->first, "its first N episodes")->check(CLI::Range(1, 10000000))->capture_default_str();
  sc->add_option("--out-dir", sa->out_dir, "where each checkpoint's results go (default RUN/select)");
  sc->add_option("--selected", sa->selected, "write the chosen iteration to this file");
  sc->add_option("--threads", sa->threads, "workers (0 = all cores)");
  sc->callback([sa] { Finish(RunSelect(*sa)); });

  auto aa = std::make_shared<AverageArgs>();
  auto* av = app.add_subcommand("average-checkpoints",
                                "one checkpoint whose weights are the mean of several (of one architecture)");
  av->add_option("checkpoints", aa->checkpoints, "checkpoint files, oldest first (the last gives the rest)")
      ->required()
      ->expected(1, -1);
  av->add_option("--out", aa->out, "checkpoint file to write")->required();
  av->callback([aa] { Finish(RunAverage(*aa)); });
}

}  // namespace law::tools
