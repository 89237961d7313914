"""Control: the whole-body controller, safety checks and target smoothing."""
