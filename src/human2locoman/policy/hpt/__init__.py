"""HPT baseline: stems, a shared Transformer trunk, one action head (Wang et al. 2024)."""
