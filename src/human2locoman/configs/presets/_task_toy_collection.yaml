# Toy Collection (unimanual and bimanual): paper Table GlobalTrain (batch size, training steps, chunk size).
batch_size: 16
steps: 60000
data:
  chunk_size: 60
  image_sizes: {main: [480, 1280], wrist: [480, 640]}  # the paper's recorded resolution
