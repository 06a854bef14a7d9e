# The small configuration of docs/RESULTS.md's supervision comparison: CMA at 32x32
# RGB-D with hidden 64, 3 DAgger iterations of 150 episodes on the default dataset
# (deploy/run-local.sh writes it to runs/local/dataset). Run once per supervision:
#   law train --config configs/small_comparison.yaml --run-dir runs/cmp_goal --set dagger.supervision=goal
seed: 2
dataset: {dir: runs/local/dataset}
policy: {hidden: 64, text_hidden: 32, depth_size: 32, rgb_size: 32, depth_channels: 16, rgb_channels: 16, spatial_embed: 8, depth_out: 16, rgb_out: 16, glove: ../shared/data/r2r_vlnce_v1-3/embeddings.json.gz}
dagger: {iterations: 3, update_size: 150, epochs: 4, batch_size: 5, lr: 1.0e-3, p: 0.5, supervision: law-pano}
collect: {envs: 6, max_steps: 250, threads: 1}
