"""Runs on disk: the MCAP recorder core, reading a run back, replay and its `--check`, message conversion."""
