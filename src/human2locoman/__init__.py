"""Human2LocoMan: cross-embodiment imitation learning for quadrupedal manipulation."""

__version__ = "0.1.0"
