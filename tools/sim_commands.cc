#include <cstdio>
#include <map>

#include "common/core/progress.h"
#include "common/eval/evaluator.h"
#include "common/sim/vec_env.h"
#include "tools/commands.h"

namespace law::tools {
namespace {

struct RunArgs {
  std::string scene;
  int envs = 4;
  int threads = 0;
  int steps = 20000;
  int width = 128, height = 128;
  uint64_t seed = 0;
};

// Steps K environments of one scene with a random agent (60% forward), resetting
// each at a random navigable point when its episode ends; reports throughput.
core::Status RunSim(const RunArgs& a) {
  LAW_ASSIGN_OR_RETURN(auto world, sim::World::Load(a.scene));
  sim::SimConfig cfg;
  cfg.camera.width = a.width;
  cfg.camera.height = a.height;
  cfg.max_steps = 100;
  sim::VecEnv env(std::vector<std::shared_ptr<const sim::World>>(a.envs, world), cfg, a.threads);
  core::Rng rng(a.seed);
  auto reset = [&](int k) {
    geometry::Pose start{world->navmesh().RandomNavigablePoint(rng),
                         geometry::QuatFromHeading(static_cast<float>(rng.Uniform(-3.14159, 3.14159)))};
    return env.Reset(k, start);
  };
  for (int k = 0; k < a.envs; ++k) LAW_RETURN_IF_ERROR(reset(k));
  core::Progress progress("sim", static_cast<uint64_t>(a.steps), "steps");
  std::vector<sim::Action> actions(a.envs);
  int episodes = 0, collisions = 0;
  for (int done = 0; done < a.steps; done += a.envs) {
    for (auto& act : actions) {
      double u = rng.Uniform();
      act = u < 0.02   ? sim::Action::kStop
            : u < 0.62 ? sim::Action::kMoveForward
            : u < 0.81 ? sim::Action::kTurnLeft
                       : sim::Action::kTurnRight;
    }
    LAW_RETURN_IF_ERROR(env.Step(actions));
    for (int k = 0; k < a.envs; ++k) {
      collisions += env.outcome(k).collided;
      if (env.outcome(k).done) {
        ++episodes;
        LAW_RETURN_IF_ERROR(reset(k));
      }
    }
    progress.Add(a.envs);
  }
  progress.Finish();
  std::printf("sim: %llu steps over %d envs on %d threads at %dx%d RGB-D: %.0f steps/s, %d episodes, %d collisions\n",
              static_cast<unsigned long long>(progress.done()), a.envs, env.num_threads(), a.width, a.height,
              progress.Rate(), episodes, collisions);
  return core::Status::Ok();
}

struct ReplayArgs {
  std::string run_dir, dataset, split = "train", scenes;
  int envs = 4;
  int threads = 0;
  int records = 0;  // 0 = every record
};

// One stored trajectory to replay: where it starts, the actions it took, and the
// poses it recorded before each (what the replay must reproduce).
struct Replay {
  const episodes::Episode* ep = nullptr;
  std::vector<sim::Action> actions;
  std::vector<geometry::Pose> poses;
};

bool SamePose(const geometry::Pose& a, const geometry::Pose& b) {
  return (a.position - b.position).norm() < 1e-4f && std::abs(std::abs(a.rotation.dot(b.rotation)) - 1.0f) < 1e-5f;
}

// Steps K environments through a run's stored trajectories: each slot resets to
// its record's episode start (switching to that episode's house) and takes the
// record's actions, rendering every view the actor rendered, with no labelling,
// recording or sending. The simulator's own cost of the actors' work: the fair
// baseline of a collecting actor. Checks every pose against the record's.
core::Status RunReplay(const ReplayArgs& a) {
  LAW_ASSIGN_OR_RETURN(auto store, OpenRunStore(a.run_dir));
  const std::string& path = store.path();
  LAW_ASSIGN_OR_RETURN(auto split, eval::OpenSplit(a.dataset, a.split, a.scenes));
  std::map<std::string, const episodes::Episode*> by_id;
  for (const auto& e : split.split.data.episodes) by_id[e.episode_id] = &e;
  // Everything is read, decoded and loaded before the clock starts.
  const size_t n = a.records > 0 ? std::min<size_t>(store.size(), static_cast<size_t>(a.records)) : store.size();
  if (n == 0) return core::Status::InvalidArgument("{}: no records to replay", path);
  std::vector<Replay> replays(n);
  int depth_size = 0, rgb_size = 0;
  uint64_t total_steps = 0;
  for (size_t i = 0; i < n; ++i) {
    LAW_ASSIGN_OR_RETURN(std::string bytes, store.Read(i));
    LAW_ASSIGN_OR_RETURN(auto r, store::DecodeTrajectory(bytes, fmt::format("{}: record {}", path, i)));
    auto ep = by_id.find(r.episode_id);
    if (ep == by_id.end())
      return core::Status::NotFound("{}: record {}: episode '{}' is not in {}/{}", path, i, r.episode_id, a.dataset,
                                    a.split);
    if (i == 0) depth_size = r.depth_size, rgb_size = r.rgb_size;
    if (r.depth_size != depth_size || r.rgb_size != rgb_size)
      return core::Status::InvalidArgument("{}: record {}: sensor sizes {}/{} differ from record 0's {}/{}", path, i,
                                           r.depth_size, r.rgb_size, depth_size, rgb_size);
    if (r.steps.empty()) return core::Status::InvalidArgument("{}: record {}: no steps", path, i);
    LAW_RETURN_IF_ERROR(split.worlds->Get(ep->second->scene_id).status());
    Replay& p = replays[i];
    p.ep = ep->second;
    for (const auto& st : r.steps) {
      if (st.taken_action < 0 || st.taken_action > 3)
        return core::Status::InvalidArgument("{}: record {}: taken action {}", path, i, st.taken_action);
      p.actions.push_back(static_cast<sim::Action>(st.taken_action));
      p.poses.push_back(st.pose);
    }
    total_steps += p.actions.size();
  }
  sim::SimConfig cfg;
  cfg.camera.width = cfg.camera.height = rgb_size;
  cfg.depth_size = depth_size;
  cfg.max_steps = 1 << 30;  // each episode ends where its record does
  const int K = static_cast<int>(std::min<size_t>(static_cast<size_t>(a.envs), n));
  sim::VecEnv env(K, cfg, a.threads);
  std::vector<int> slot_replay(K, -1);
  std::vector<size_t> slot_t(K, 0);
  size_t next = 0;
  uint64_t mismatched = 0, episodes = 0;
  auto start = [&](int k) -> core::Status {
    slot_replay[k] = -1;
    if (next == n) return core::Status::Ok();
    const Replay& p = replays[next];
    LAW_ASSIGN_OR_RETURN(auto world, split.worlds->Get(p.ep->scene_id));
    LAW_RETURN_IF_ERROR(env.Reset(k, world, {p.ep->start_position, p.ep->StartQuat()}));
    slot_replay[k] = static_cast<int>(next++);
    slot_t[k] = 0;
    return core::Status::Ok();
  };
  core::Progress progress("replay", total_steps, "steps");
  for (int k = 0; k < K; ++k) LAW_RETURN_IF_ERROR(start(k));
  std::vector<sim::Action> actions(K, sim::Action::kStop);
  std::vector<bool> active(K);
  while (true) {
    int running = 0;
    for (int k = 0; k < K; ++k) {
      active[k] = slot_replay[k] >= 0;
      if (!active[k]) continue;
      ++running;
      const Replay& p = replays[slot_replay[k]];
      mismatched += !SamePose(env.sim(k).pose(), p.poses[slot_t[k]]);
      actions[k] = p.actions[slot_t[k]];
    }
    if (running == 0) break;
    LAW_RETURN_IF_ERROR(env.Step(actions, active));
    progress.Add(static_cast<uint64_t>(running));
    for (int k = 0; k < K; ++k) {
      if (!active[k] || ++slot_t[k] < replays[slot_replay[k]].actions.size()) continue;
      ++episodes;
      LAW_RETURN_IF_ERROR(start(k));
    }
  }
  progress.Finish();
  std::printf(
      "replay: %llu steps of %llu episodes over %d envs on %d threads at %d/%d depth/RGB: %.0f steps/s; "
      "%llu of %llu poses differ from the record's\n",
      static_cast<unsigned long long>(progress.done()), static_cast<unsigned long long>(episodes), K, env.num_threads(),
      depth_size, rgb_size, progress.Rate(), static_cast<unsigned long long>(mismatched),
      static_cast<unsigned long long>(total_steps));
  if (mismatched > 0)
    return core::Status::InvalidArgument(
        "{}: {} of {} replayed poses differ from the stored ones: is {} the dataset the run collected from?", path,
        mismatched, total_steps, a.dataset);
  return core::Status::Ok();
}

}  // namespace

void RegisterSimCommands(CLI::App& app) {
  auto* sim_cmd = app.add_subcommand("sim", "run simulators");
  sim_cmd->require_subcommand(1);
  auto args = std::make_shared<RunArgs>();
  auto* r = sim_cmd->add_subcommand("run", "step K environments with a random agent and report steps/s");
  r->add_option("--scene", args->scene, "scene file (.glb)")->required();
  r->add_option("--envs", args->envs, "environments")->check(CLI::Range(1, 1024));
  r->add_option("--threads", args->threads, "worker threads (0 = all cores)")->check(CLI::Range(0, 256));
  r->add_option("--steps", args->steps, "total steps")->check(CLI::Range(1, 1 << 30));
  r->add_option("--width", args->width, "pixels")->check(CLI::Range(1, 4096));
  r->add_option("--height", args->height, "pixels")->check(CLI::Range(1, 4096));
  r->add_option("--seed", args->seed, "random agent seed");
  r->callback([args] { Finish(RunSim(*args)); });
  auto ra = std::make_shared<ReplayArgs>();
  auto* rp = sim_cmd->add_subcommand(
      "replay",
      "step K environments through a run's stored trajectories (the actors' views, no labelling) and report steps/s");
  rp->add_option("--run-dir", ra->run_dir, "run directory (its trajectories.log)")->required();
  rp->add_option("--dataset", ra->dataset, "the dataset the run collected from")->required();
  rp->add_option("--split", ra->split, "its split");
  rp->add_option("--scenes", ra->scenes, "scenes directory (default DATASET/scenes)");
  rp->add_option("--envs", ra->envs, "environments")->check(CLI::Range(1, 1024));
  rp->add_option("--threads", ra->threads, "worker threads (0 = all cores)")->check(CLI::Range(0, 256));
  rp->add_option("--records", ra->records, "replay the first N records (0 = all)")->check(CLI::Range(0, 1 << 30));
  rp->callback([ra] { Finish(RunReplay(*ra)); });
}

}  // namespace law::tools
