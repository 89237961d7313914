# Shoe Rack Organization, unimanual: paper Table GlobalTrain (batch size, training steps, chunk size).
batch_size: 24
steps: 80000
data:
  chunk_size: 180
  image_sizes: {main: [480, 1280], wrist: [480, 640]}  # the paper's recorded resolution
