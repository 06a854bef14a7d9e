# scripts/experiment-law-vs-goal.sh --preset wide: the four-hour preset's data,
# encoders and schedule with round 4's best model and length (docs/RECIPE.md,
# rounds 4-5, chosen on the dev split): GRUs of 128 (instruction encoder 64)
# and 5 DAgger iterations after the teacher-forcing phase (beta = 0.5^i down to
# 0.031), each one epoch over the aggregate; batch 16 at lr 2e-3. Each run's
# checkpoint is chosen on val_seen's first 800 episodes (the four-hour preset's
# 200 give SR within +-0.06, more than its checkpoints differ). About 11 min a
# run on 2 cores (twice the four-hour preset's), so the 21 runs take ~4 h.
seed: 1
dataset: {dir: set-by-the-script}
policy: {hidden: 128, text_hidden: 64, depth_size: 32, rgb_size: 32, depth_channels: 16, rgb_channels: 16, spatial_embed: 8, depth_out: 16, rgb_out: 16, glove: ../shared/data/r2r_vlnce_v1-3/embeddings.json.gz}
dagger: {iterations: 6, tf_episodes: 3000, tf_epochs: 4, update_size: 1000, epochs: 1, batch_size: 16, lr: 2.0e-3, p: 0.5, supervision: law-pano}
collect: {envs: 4, max_steps: 250, threads: 1}
checkpoints: {keep: 10}
