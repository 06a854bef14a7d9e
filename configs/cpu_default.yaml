# DAgger with LAW supervision at the CPU default size (the paper's CMA structure,
# smaller encoders and GRUs, 64x64 RGB-D). VLN-CE's DAgger defaults otherwise,
# except update_size, which is sized for one machine.
seed: 0
dataset:
  dir: data/default
  split: train
policy:
  model: cma
  hidden: 128
  text_hidden: 64
  depth_size: 64
  rgb_size: 64
  depth_channels: 32
  rgb_channels: 64
  spatial_embed: 16
  depth_out: 32
  rgb_out: 64
  glove: ../shared/data/r2r_vlnce_v1-3/embeddings.json.gz
dagger:
  iterations: 5
  update_size: 200
  epochs: 4
  tf_episodes: 0       # iteration 0 (teacher forcing) as a phase of its own size (0: update_size)
  tf_epochs: -1        # and its epochs (-1: epochs)
  batch_size: 5
  lr: 2.5e-4
  lr_decay: 1          # iteration i trains at lr * lr_decay^i (1: constant, as VLN-CE)
  p: 0.75
  supervision: law-pano
  inflection_coef: 3.2
  progress_alpha: 1.0
  stop_weight: 1       # extra loss weight of the steps labelled STOP (1: VLN-CE; docs/RECIPE.md round 7)
  stop_radius: 0.5     # the oracles STOP within this of their last target (0.5: VLN-CE, DESIGN.md)
  law_lookahead: 0.5   # LAW's candidates: waypoints farther than this from the agent (0.5: LAW's rule, DESIGN.md)
  sample_actions: true # where the policy acts it samples (VLN-CE); false: its most likely action, as in evaluation
  grad_clip: 10        # L2 norm; above every normal step measured, so it bites only on outliers (0: off)
  train_threads: 0     # compute threads while training (0: every core); acting uses one
  train_kernels: fused # fused: C++ loops over unpadded episodes (CPU); eager: LibTorch's modules (the reference)
  feature_cache_mb: 4096  # frozen encoders: records trained on once are kept as features, up to this (0: off)
collect:
  envs: 8
  max_steps: 500
checkpoints:
  keep: 3
# law-learner / law-actor (docs/ARCHITECTURE.md "The service")
service:
  mode: sync           # sync: actors pause while the learner trains (the paper); async: they go on
  max_policy_lag: -1   # async: older records are stored but not trained on (-1: no limit)
  outbox_bytes: 268435456
  resend_seconds: 10
  drain_seconds: 60    # sync: how long the learner waits for actors to pause before it trains without them
  flush_seconds: 120   # at the end: how long it waits for actors to finish, send and stop
  device: cpu          # or cuda / cuda:N with a CUDA LibTorch (README "GPU")
  store_direct_io: true  # the store's appends bypass the page cache where the file system allows (false: never)
