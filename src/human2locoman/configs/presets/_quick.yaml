# Minutes on a 2-core CPU: the paper's model sizes at small images (main 60x160, wrist 60x80), short chunks.
batch_size: 8
steps: 400
eval_every: 100
eval_batches: 4
checkpoint_every: 100
log_every: 20
num_workers: 1
data:
  chunk_size: 20
  image_sizes: {main: [60, 160], wrist: [60, 80]}
