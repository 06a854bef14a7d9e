// Training configuration (YAML, as habitat/VLN-CE configs): every key can be
// overridden with "section.key=value". Unknown keys are errors naming the key.
#pragma once

#include <string>
#include <vector>

#include "common/core/status.h"
#include "common/policy/policy.h"

namespace law::config {

// service.mode: sync, the paper's regime (actors pause while the learner
// trains), or async (they go on collecting with the weights they have).
enum class ServiceMode { kSync, kAsync };
const char* Name(ServiceMode m);

struct TrainConfig {
  uint64_t seed = 0;
  // dataset
  std::string dataset_dir = "data/default";
  std::string split = "train";
  std::string scenes_dir;  // default DATASET/scenes
  // policy
  policy::PolicyConfig policy;
  // dagger (VLN-CE defaults)
  int iterations = 10;
  int update_size = 5000;  // new episodes per iteration
  int epochs = 4;          // passes over the aggregate per iteration
  // Iteration 0 (beta = 1: teacher forcing) may be its own phase, as VLN-CE
  // trains on teacher-forced episodes before DAgger: its episodes (0: update_size)
  // and epochs (-1: epochs).
  int tf_episodes = 0;
  int tf_epochs = -1;
  int batch_size = 5;  // episodes
  double lr = 2.5e-4;
  double lr_decay = 1;                   // iteration i trains at lr * lr_decay^i (1: constant, as VLN-CE)
  double p = 0.75;                       // beta = p^i
  std::string supervision = "law-pano";  // or "goal->law-pano", "goal->goal+law-pano", "goal->goal|law-pano"
  int switch_iteration = 1;              // first iteration of the part after "->"
  float inflection_coef = 3.2f;
  float progress_alpha = 1.0f;
  // The loss weight of steps labelled STOP, on top of the inflection weight (1:
  // VLN-CE's loss). The oracles say STOP once an episode, within 0.5 m of the goal.
  float stop_weight = 1.0f;
  // The oracles STOP within this geodesic distance of their final target (VLN-CE's
  // goal radius 0.5 m, DESIGN.md); larger values teach stopping nearer the 3 m of
  // success. A training choice: evaluation and its metrics do not change.
  float stop_radius = 0.5f;
  // LAW's candidates are the waypoints farther than this from the agent (0.5 m in
  // LAW's rule, DESIGN.md). Larger values make LAW step aim farther along its dense
  // path, so its labels hang less on where exactly the agent stands (docs/RECIPE.md,
  // "Why LAW step's agents stop less"). A training choice, as stop_radius.
  float law_lookahead = 0.5f;
  // Where the policy acts (probability 1 - beta), it samples its action (VLN-CE,
  // DESIGN.md) or, false, takes the most likely one, as evaluation does.
  bool sample_actions = true;
  // Gradients above this L2 norm are scaled down to it (0: no clipping). 10 is
  // above every step of normal training measured (docs/RELIABILITY.md, "Training
  // cannot publish poison": max 3.8, p99 1.9 at the experiment preset's size), so
  // it bites only on an outlier batch; VLN-CE does not clip.
  double grad_clip = 10;
  int train_threads = 0;  // LibTorch threads while training (0: every core; acting uses 1)
  // The training pass's kernels (policy::TrainKernels): "fused" (the recurrences and
  // the text attention as C++ loops over unpadded episodes, CPU) or "eager" (LibTorch's
  // modules over padded batches, the reference; a CUDA device always trains eager).
  std::string train_kernels = "fused";
  // Memory for the trainer's feature cache (learner/trainer.h): with frozen
  // encoders, records trained on once are kept as features (0: off).
  double feature_cache_mb = 4096;
  // collection
  int envs = 4;
  int threads = 0;
  int max_steps = 500;
  // checkpoints
  int keep_checkpoints = 3;
  double checkpoint_retry_seconds = 5;  // a checkpoint that cannot be written is retried this often
  // service (law-learner / law-actor)
  ServiceMode mode = ServiceMode::kSync;
  int max_policy_lag = -1;                  // async: records older than this many versions at arrival are
                                            // stored but not trained on (-1: no limit)
  uint64_t max_record_bytes = 64ull << 20;  // larger trajectory samples are refused
  uint64_t outbox_bytes = 256ull << 20;     // an actor's unacked trajectories; collection pauses above
  double resend_seconds = 10;               // an unacked trajectory is sent again after this long
  double drain_seconds = 60;                // sync: how long the learner waits for actors to pause
  double flush_seconds = 120;               // at the end: how long it waits for actors to flush and stop
  std::string device = "cpu";               // the learner's LibTorch device: cpu, or cuda[:N] on a CUDA build
  bool store_direct_io = true;              // the learner's store appends with O_DIRECT where the file system takes it

  static core::Result<TrainConfig> FromYaml(const std::string& yaml, const std::vector<std::string>& overrides = {});
  static core::Result<TrainConfig> FromFile(const std::string& path, const std::vector<std::string>& overrides = {});
  std::string ToYaml() const;
};

}  // namespace law::config
