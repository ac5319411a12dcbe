"""Where the tests find the repository's files (scenes, models, test data)."""

from __future__ import annotations

from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
SCENES = REPO / "scenes"
ASSETS = SCENES / "assets"
DATA = Path(__file__).resolve().parent / "data"  # small models copied for the tests (LICENSES.md)
