"""Deployment: the policy runner (chunked execution, temporal ensembling, background inference) and the
ZeroMQ robot bridge (``docs/robot-bridge.md``)."""
