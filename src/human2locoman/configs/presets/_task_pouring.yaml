# Pouring, bimanual: paper Table GlobalTrain (batch size, training steps, chunk size).
batch_size: 24
steps: 80000
data: {chunk_size: 180}
