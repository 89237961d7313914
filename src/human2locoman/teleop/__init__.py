"""Teleoperation: XR sources, motion mapping, gestures, the teleop loop and the recorder."""
