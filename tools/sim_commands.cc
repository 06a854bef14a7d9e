#include <cstdio>

#include "common/core/progress.h"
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
}

}  // namespace law::tools
