"""MXT-Agg: the paper's ablation of MXT with aggregated tokenizers and one detokenizer."""
