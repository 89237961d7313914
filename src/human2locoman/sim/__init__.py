"""Simulation: MJCF assets, the LocoMan robot, the human demonstrator, scenes, cameras and the gymnasium env."""
