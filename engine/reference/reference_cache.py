"""The on-disk cache of ray-traced reference AO images.

A reference at 640x480 and 256 spp costs tens of seconds; comparing several effects against it, or
re-running a comparison, should not. Each result is one ``.npz`` file named by a SHA-256 over
everything it depends on: the triangles traced (their world-space corner positions, so the same
geometry from another file name hits, and any edit to the model misses), the camera, the image
size, the radius, the sample count, the weighting, and `ALGORITHM_VERSION` (bumped whenever the
sampling or the geometry code changes what a key would produce).

Location: ``$KURV_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/kurv/reference``, else
``~/.cache/kurv/reference``. Deleting the folder is always safe.
"""

from __future__ import annotations

import hashlib
import json
import os
import zipfile
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from kurv.engine.output import atomic_path
from kurv.engine.params import to_dict
from kurv.engine.scene.camera import Camera

ALGORITHM_VERSION = 2  # 2: float64 camera rays, ray offsets of a few ulps
CACHE_ENV = "KURV_CACHE_DIR"


def default_cache_dir() -> Path:
    """Where reference images are cached (see the module docstring)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "kurv" / "reference"


class ReferenceCache:
    """Stores and finds reference results by key.

    Args:
        root: the cache folder; by default `default_cache_dir()`.
    """

    def __init__(self, root: str | os.PathLike | None = None):
        self.root = Path(root) if root is not None else default_cache_dir()

    @staticmethod
    def key(geometry: bytes | Iterable[bytes], camera: Camera, size: tuple[int, int],
            **settings: Any) -> str:
        """The key of a result: a hex digest over the geometry (bytes, or its pieces in order:
        the same digest), camera, size and settings."""
        digest = hashlib.sha256()
        for piece in [geometry] if isinstance(geometry, bytes | bytearray) else geometry:
            digest.update(piece)
        described = {
            "version": ALGORITHM_VERSION,
            "geometry": digest.hexdigest(),
            "camera": to_dict(camera),
            "size": list(size),
            "settings": settings,
        }
        text = json.dumps(described, sort_keys=True, default=float)
        return hashlib.sha256(text.encode()).hexdigest()[:32]

    def path(self, key: str) -> Path:
        """The file a result with `key` is stored in."""
        return self.root / f"{key}.npz"

    def load(self, key: str) -> dict[str, np.ndarray] | None:
        """The arrays stored under `key`, or None (also for an unreadable, truncated file)."""
        path = self.path(key)
        if not path.is_file():
            return None
        try:
            with np.load(path, allow_pickle=False) as data:
                return {name: data[name] for name in data.files}
        except (OSError, ValueError, zipfile.BadZipFile, EOFError):
            return None

    def store(self, key: str, arrays: dict[str, np.ndarray]) -> Path:
        """Store `arrays` under `key` (atomically); returns the file written."""
        path = self.path(key)
        with atomic_path(path) as tmp, open(tmp, "wb") as f:
            np.savez(f, **arrays)  # type: ignore[arg-type]  # numpy's stub: allow_pickle
        return path
