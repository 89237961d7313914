"""Evaluation: closed-loop rollouts of checkpoints on tasks, metrics, reports (``h2l eval``)."""
