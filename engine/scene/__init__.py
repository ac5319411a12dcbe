"""Scenes: models loaded into world-space batches, the camera, and TOML scene files."""
