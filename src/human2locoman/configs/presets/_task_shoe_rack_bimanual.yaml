# Shoe Rack Organization, bimanual: paper Table GlobalTrain (batch size, training steps, chunk size).
batch_size: 24
steps: 100000
data:
  chunk_size: 120
  image_sizes: {main: [480, 1280], wrist: [480, 640]}  # the paper's recorded resolution
