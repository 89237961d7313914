"""MXT: the Modularized Cross-embodiment Transformer (paper Sec. III-C, appendix tables)."""
