# The presets of scripts/experiment-law-vs-goal.sh (--preset NAME), the one place
# they are defined (read by `law experiment-preset`, tools/experiment_presets.h).
# Per preset:
#   config    the training config every run of the experiment uses
#   dataset   the sizes `law dataset gen` makes each dataset with (houses and
#             val_unseen houses, episodes per house in train and in each val split;
#             two_floor_every: one house in N has two floors, 0 none)
#   pretrain  the encoders' pretraining per dataset (law pretrain-encoders: frames,
#             epochs), loaded frozen by every run; absent: random encoders trained
#             end to end
#   select    the val_seen episodes every checkpoint of a run is evaluated on to
#             choose the run's checkpoint (val_unseen never chooses anything)
#   seeds     the default --seeds; parts: the default --parts (main, ablation, r2r-like)
#   pack      the default --pack (the compact copy the repository keeps); absent:
#             none. A pre-registered call packs into docs/results/preregistered.
smoke:  # the pipeline in minutes (its test; numbers mean nothing)
  config: configs/experiment/smoke.yaml
  dataset: {houses: 2, val_unseen_houses: 1, episodes_per_house: 8, val_episodes_per_house: 6, two_floor_every: 0}
  pretrain: {frames: 200, epochs: 1}
  select: 6
  seeds: "2"
  parts: [main]
# 80 + 20 houses, checkpoints chosen on 800 val_seen episodes (200 resolve SR to
# +-0.06, more than a run's checkpoints differ; docs/RECIPE.md round 6; the
# committed four-hour results chose on 200, their summary.json says so).
wide-stop:  # the default: GRUs of 128, STOP radius 1.5 m, ~4 h for 21 runs on 2 cores
  config: configs/experiment/wide-stop.yaml
  dataset: {houses: 80, val_unseen_houses: 20, episodes_per_house: 50, val_episodes_per_house: 20}
  pretrain: {frames: 20000, epochs: 8}
  select: 800
  seeds: "3"
  parts: [main, ablation, r2r-like]
  pack: docs/results/wide-stop
wide-stop-la:  # wide-stop with LAW's candidates beyond 1.0 m
  config: configs/experiment/wide-stop-la.yaml
  dataset: {houses: 80, val_unseen_houses: 20, episodes_per_house: 50, val_episodes_per_house: 20}
  pretrain: {frames: 20000, epochs: 8}
  select: 800
  seeds: "3"
  parts: [main, ablation, r2r-like]
  pack: docs/results/wide-stop-la
wide:  # wide-stop at the 0.5 m radius
  config: configs/experiment/wide.yaml
  dataset: {houses: 80, val_unseen_houses: 20, episodes_per_house: 50, val_episodes_per_house: 20}
  pretrain: {frames: 20000, epochs: 8}
  select: 800
  seeds: "3"
  parts: [main, ablation, r2r-like]
  pack: docs/results/wide
four-hour:  # GRUs of 64, 3 DAgger iterations: 6-7 min a run
  config: configs/experiment/four-hour.yaml
  dataset: {houses: 80, val_unseen_houses: 20, episodes_per_house: 50, val_episodes_per_house: 20}
  pretrain: {frames: 20000, epochs: 8}
  select: 800
  seeds: "3"
  parts: [main, ablation, r2r-like]
  pack: docs/results/four-hour
hour:  # the earlier, smaller recipe (10 houses; 3 DAgger iterations of 150)
  config: configs/experiment/hour.yaml
  dataset: {houses: 10, val_unseen_houses: 8, episodes_per_house: 50, val_episodes_per_house: 20}
  select: 100
  seeds: "3"
  parts: [main, ablation, r2r-like]
paper:  # the paper's model sizes and VLN-CE's schedule, for bigger machines
  config: configs/paper.yaml
  dataset: {houses: 60, val_unseen_houses: 11, episodes_per_house: 180, val_episodes_per_house: 30}
  select: 500
  seeds: "3"
  parts: [main, ablation, r2r-like]
