"""Writing results atomically: a file appears complete or not at all.

Each writer renders into a temporary file in the destination folder and renames it into place,
so a failure (bad input found late, a full disk, Ctrl-C) never leaves a partial output file.
A missing destination folder is made (`make_folder` tells whether it had to be).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from PIL import Image

from kurv.engine.errors import KurvError


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path next to `path`; on success it is renamed to `path`.

    Raises:
        KurvError: the file cannot be written (no such folder, no permission, disk full, ...).
    """
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=path.suffix, dir=path.parent)
        os.close(fd)
        os.chmod(tmp, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual permissions
        yield Path(tmp)
        os.replace(tmp, path)
    except OSError as err:
        raise KurvError(f"cannot write the file ({err.strerror or err})", path) from None
    finally:
        if tmp is not None and os.path.exists(tmp):
            os.unlink(tmp)


def make_folder(path: str | os.PathLike) -> bool:
    """Create the folder `path` and its missing parents; whether it was missing (a command
    that writes into a folder it had to create says so).

    Raises:
        KurvError: the folder cannot be made (a file in the way, no permission, ...).
    """
    path = Path(path)
    try:
        if path.is_dir():
            return False
        path.mkdir(parents=True, exist_ok=True)
    except (FileExistsError, NotADirectoryError):
        raise KurvError("cannot make the folder: a file is in the way", path) from None
    except OSError as err:
        raise KurvError(f"cannot make the folder ({err.strerror or err})", path) from None
    return True


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_png(path: str | os.PathLike, image: np.ndarray) -> None:
    """Write an (h, w, 3) or (h, w, 4) uint8 image as PNG, atomically."""
    with atomic_path(path) as tmp:
        Image.fromarray(image).save(tmp, format="PNG")


def write_npy(path: str | os.PathLike, array: np.ndarray) -> None:
    """Write an array as .npy (float32 unless it is already another dtype), atomically."""
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        np.save(f, array)


def write_text(path: str | os.PathLike, text: str) -> None:
    """Write a text file (JSON, CSV, TOML), atomically."""
    with atomic_path(path) as tmp:
        Path(tmp).write_text(text, encoding="utf-8")


def write_gif(path: str | os.PathLike, frames: list[np.ndarray], frame_ms: float) -> None:
    """Write (h, w, 3) uint8 frames as an animated GIF that loops (Pillow), atomically; each
    frame shows for `frame_ms` milliseconds (GIF keeps hundredths of a second)."""
    images = [Image.fromarray(f) for f in frames]
    with atomic_path(path) as tmp:
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=max(20, round(frame_ms)), loop=0)
