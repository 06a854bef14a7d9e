# scripts/experiment-law-vs-goal.sh --preset hour: every run of the experiment
# trains with this config; only seed and dagger.supervision differ. The small
# CMA (hidden 64, 32x32 RGB-D, frozen GloVe), sized so that
# 3 seeds of goal and LAW pano, evaluated, take about an hour on 2 cores.
seed: 1
dataset: {dir: set-by-the-script}
policy: {hidden: 64, text_hidden: 32, depth_size: 32, rgb_size: 32, depth_channels: 16, rgb_channels: 16, spatial_embed: 8, depth_out: 16, rgb_out: 16, glove: ../shared/data/r2r_vlnce_v1-3/embeddings.json.gz}
dagger: {iterations: 3, update_size: 150, epochs: 4, batch_size: 5, lr: 1.0e-3, p: 0.5, supervision: law-pano}
collect: {envs: 4, max_steps: 250, threads: 1}
checkpoints: {keep: 10}
