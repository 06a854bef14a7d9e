# scripts/experiment-law-vs-goal.sh --preset four-hour: every run of the
# experiment trains with this config; only seed and dagger.supervision differ,
# and the script loads the dataset's pretrained encoders (law pretrain-encoders,
# frozen). The small CMA (hidden 64, 32x32 RGB-D, frozen GloVe) of the hour
# preset; the recipe (chosen on a separate dev dataset, docs/RECIPE.md, which
# also lists what differs from the paper):
# a teacher-forcing phase of 3000 episodes, 4 epochs (VLN-CE trains on
# teacher-forced episodes first), then 3 DAgger iterations of 1000 episodes with
# beta = 0.5^i (0.5, 0.25, 0.125), each training one epoch over the aggregate;
# batch 16 at lr 2e-3. 21 runs (3 seeds x goal, LAW pano, step, #2, #4 on the
# benchmark dataset, goal and LAW pano on the R2R-like one) take about four
# hours on 2 cores.
seed: 1
dataset: {dir: set-by-the-script}
policy: {hidden: 64, text_hidden: 32, depth_size: 32, rgb_size: 32, depth_channels: 16, rgb_channels: 16, spatial_embed: 8, depth_out: 16, rgb_out: 16, glove: ../shared/data/r2r_vlnce_v1-3/embeddings.json.gz}
dagger: {iterations: 4, tf_episodes: 3000, tf_epochs: 4, update_size: 1000, epochs: 1, batch_size: 16, lr: 2.0e-3, p: 0.5, supervision: law-pano}
collect: {envs: 4, max_steps: 250, threads: 1}
checkpoints: {keep: 10}
