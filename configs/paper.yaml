# The paper's sizes (CMA: hidden 512, RGB 224x224, depth 256x256) with VLN-CE's
# DAgger schedule: 10 iterations of 5000 episodes, 4 epochs, batch 5, p 0.75.
seed: 0
dataset:
  dir: data/default
  split: train
policy:
  model: cma
  hidden: 512
  text_hidden: 128
  depth_size: 256
  rgb_size: 224
  depth_channels: 128
  rgb_channels: 2048
  spatial_embed: 64
  depth_out: 128
  rgb_out: 256
  glove: ../shared/data/r2r_vlnce_v1-3/embeddings.json.gz
dagger:
  iterations: 10
  update_size: 5000
  epochs: 4
  batch_size: 5
  lr: 2.5e-4
  p: 0.75
  supervision: law-pano
collect:
  envs: 8
