# Seconds on 2 CPU cores: tiny images, a tiny model, a few steps (tests, `h2l demo --preset smoke`).
batch_size: 4
steps: 12
eval_every: 6
eval_batches: 2
checkpoint_every: 6
log_every: 3
num_workers: 0
data:
  chunk_size: 8
  image_sizes: {main: [32, 64], wrist: [32, 32]}
  val_fraction: 0.25
