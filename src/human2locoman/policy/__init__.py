"""Policies: MXT and the baselines behind one registry, inference and export."""
