# scripts/experiment-law-vs-goal.sh --preset smoke: the whole pipeline in a few
# minutes (its test); the numbers mean nothing.
seed: 1
dataset: {dir: set-by-the-script}
policy: {hidden: 16, text_hidden: 8, depth_size: 16, rgb_size: 16, depth_channels: 4, rgb_channels: 4, spatial_embed: 4, depth_out: 4, rgb_out: 4, glove: ../shared/data/r2r_vlnce_v1-3/embeddings.json.gz}
dagger: {iterations: 2, update_size: 6, epochs: 1, batch_size: 3, lr: 1.0e-3, p: 0.5, supervision: law-pano}
collect: {envs: 2, max_steps: 60, threads: 1}
checkpoints: {keep: 10}
