# scripts/experiment-law-vs-goal.sh --preset wide-stop: the wide preset
# (configs/experiment/wide.yaml: GRUs of 128, 5 DAgger iterations after the
# teacher-forcing phase, checkpoints chosen on val_seen's first 800 episodes)
# with the oracles saying STOP within 1.5 m of the goal (or of LAW's last
# waypoint) instead of VLN-CE's 0.5 m: docs/RECIPE.md round 7, chosen on the dev
# split among 0.5, 1.0, 1.5 and 2.0. Success is still a STOP within 3 m. About
# 11 min a run on 2 cores; the 21 runs took 3 h 55 min (docs/RESULTS-wide-stop.md).
seed: 1
dataset: {dir: set-by-the-script}
policy: {hidden: 128, text_hidden: 64, depth_size: 32, rgb_size: 32, depth_channels: 16, rgb_channels: 16, spatial_embed: 8, depth_out: 16, rgb_out: 16, glove: ../shared/data/r2r_vlnce_v1-3/embeddings.json.gz}
dagger: {iterations: 6, tf_episodes: 3000, tf_epochs: 4, update_size: 1000, epochs: 1, batch_size: 16, lr: 2.0e-3, p: 0.5, supervision: law-pano, stop_radius: 1.5}
collect: {envs: 4, max_steps: 250, threads: 1}
checkpoints: {keep: 10}
