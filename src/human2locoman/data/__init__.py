"""The training data: episode files, validation, datasets, statistics and caches."""
