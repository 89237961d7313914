"""Training: presets, the trainer, checkpoints, distributed and mixed-precision helpers."""
