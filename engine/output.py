"""Writing results atomically: a file appears complete or not at all.

Each writer renders into a temporary file in the destination folder and renames it into place,
so a failure (bad input found late, a full disk, Ctrl-C) never leaves a partial output file.
A missing destination folder is made (`make_folder` tells whether it had to be).
"""

from __future__ import annotations

import contextlib
import os
import tempfile
from collections.abc import Iterable, Iterator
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


def write_gif(path: str | Path, frames: Iterable[np.ndarray], frame_ms: float) -> int:
    """Write (h, w, 3) uint8 frames as an animated GIF that loops, atomically, one frame at a
    time: each is appended to the file as it comes, so memory holds two frames (this one and the
    last) whatever the count. A frame after the first is cut to the rectangle that changed
    since the last and quantised there (its own 256 colours, as Pillow's GIF writer does); the
    rest of the picture stays. Each frame shows for `frame_ms` milliseconds (GIF keeps
    hundredths of a second). Returns the frame count.

    Pillow's own ``save_all`` keeps every frame until the end (it compares neighbours), so the
    file is written with its documented frame encoders, ``getheader`` and ``getdata``.
    """
    from PIL import GifImagePlugin

    duration = max(20, round(frame_ms))
    count, last = 0, None
    with atomic_path(path) as tmp, open(tmp, "wb") as f:
        for frame in frames:
            frame = np.ascontiguousarray(frame[..., :3])
            if last is None:
                image = Image.fromarray(frame).convert("P", palette=Image.Palette.ADAPTIVE)
                header, _ = GifImagePlugin.getheader(image, info={"loop": 0,
                                                                  "duration": duration})
                f.writelines(header)
                offset = (0, 0)
            else:
                if frame.shape != last.shape:
                    raise KurvError(f"frame {count} is {frame.shape[1]}x{frame.shape[0]}, the "
                                    f"first {last.shape[1]}x{last.shape[0]}: a GIF's frames "
                                    "share one size", path)
                rows, cols = np.nonzero(np.any(frame != last, axis=-1))
                if len(rows):
                    y0, y1, x0, x1 = rows.min(), rows.max() + 1, cols.min(), cols.max() + 1
                else:  # nothing changed: one pixel, so the frame still takes its time
                    y0, y1, x0, x1 = 0, 1, 0, 1
                image = Image.fromarray(frame[y0:y1, x0:x1]).convert(
                    "P", palette=Image.Palette.ADAPTIVE)
                offset = (int(x0), int(y0))
            f.writelines(GifImagePlugin.getdata(image, offset, duration=duration,
                                                include_color_table=True))
            f.flush()  # on disk, not in memory
            last = frame
            count += 1
        if count == 0:
            raise KurvError("no frames to write", path)
        f.write(b";")  # the GIF trailer
    return count


VIDEO_EXTRA = "pip install 'kurv[video]'"  # imageio and imageio-ffmpeg, pinned in pyproject.toml


def video_problem() -> str | None:
    """Why an MP4 cannot be written here (the optional video extra is missing), or None."""
    import importlib.util

    missing = [m for m in ("imageio", "imageio_ffmpeg") if importlib.util.find_spec(m) is None]
    if missing:
        return (f"writing MP4 needs {' and '.join(n.replace('_', '-') for n in missing)}, "
                f"the optional video extra: {VIDEO_EXTRA}")
    return None


def write_mp4(path: str | Path, frames: Iterable[np.ndarray], fps: float) -> int:
    """Write (h, w, 3) uint8 frames as an H.264 MP4 (yuv420p, what players and browsers take)
    at `fps` frames per second, atomically, streamed to ffmpeg one frame at a time. yuv420p
    needs even sides: an odd width or height is padded by one pixel (edge repeated), never
    scaled. Returns the frame count.

    Raises:
        KurvError: the video extra is missing (`video_problem`), or ffmpeg fails.
    """
    problem = video_problem()
    if problem:
        raise KurvError(problem, path)
    import imageio.v2 as imageio

    count = 0
    with atomic_path(path) as tmp:
        writer = imageio.get_writer(tmp, format="FFMPEG", fps=fps, codec="libx264",
                                    pixelformat="yuv420p", quality=8, macro_block_size=1,
                                    ffmpeg_log_level="error")
        try:
            for frame in frames:
                h, w = frame.shape[:2]
                frame = np.pad(frame[..., :3], ((0, h % 2), (0, w % 2), (0, 0)), mode="edge")
                writer.append_data(frame)
                count += 1
        finally:
            writer.close()
        if count == 0:
            raise KurvError("no frames to write", path)
    return count
