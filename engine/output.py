"""Writing results atomically: a file appears complete or not at all, where it was checked.

Each writer renders into a temporary file in the destination folder and renames it into place,
so a failure (bad input found late, a full disk, Ctrl-C) never leaves a partial output file.
A missing destination folder is made (`make_folder` tells whether it had to be).

* **One folder handle.** The destination folder is opened once; the target is checked, the
  temporary file made and renamed through that handle (``dir_fd``; the writer gets a
  ``/proc/PID/fd`` path into it, which a child process such as ffmpeg can open too), so a
  folder swapped for a symbolic link meanwhile cannot send the file elsewhere. With `within`
  (a scene file's ``output``), the folders below `within` are opened one by one without
  following symbolic links: the file lands inside `within` or not at all.
* **Only regular files are replaced.** A FIFO, a device, a socket, a folder or a symbolic link
  at the target is refused (writing to a FIFO would block, to a device would write the device);
  replacing a read-only file is done, and said in one warning line. A path ending with ``/``
  names a folder and is refused as a file.
* **No temporary file survives a signal.** Ctrl-C, SIGTERM and SIGHUP wait while a temporary
  file is made and its name kept, and while it is renamed or removed (`held_signals`).
* **All or nothing.** Inside an `OutputBatch` the files are renamed into place together when
  the batch ends (an interrupted ``kurv profile`` leaves none of its outputs, not some).
"""

from __future__ import annotations

import contextlib
import os
import secrets
import signal
import stat
import threading
from collections.abc import Iterable, Iterator
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

from kurv.engine.errors import KurvError, say

ENDING_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                       if hasattr(signal, name))
_DIRECTORY = getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0)
_KINDS = ((stat.S_ISLNK, "a symbolic link"), (stat.S_ISDIR, "a folder"),
          (stat.S_ISFIFO, "a named pipe (FIFO)"), (stat.S_ISCHR, "a device"),
          (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket"))


_held_depth = 0  # nesting of held_signals blocks in the main thread
_held: list[int] = []  # the ending signals that came during the outermost one, in order


@contextlib.contextmanager
def held_signals() -> Iterator[None]:
    """Ctrl-C, SIGTERM and SIGHUP wait while this block runs (they are noted, then delivered
    as it ends), so that a temporary file is made and its name kept, or removed, as one step:
    a signal between ``mkstemp`` creating the file and the name reaching the variable that the
    clean-up reads left a 0-byte temporary file behind.

    Blocking the signals (``pthread_sigmask``) is not enough alone: the mask is the calling
    thread's, and a process with other threads (llvmpipe's, Embree's, a thread pool's) has the
    kernel hand the signal to one of those, after which Python runs its handler in the main
    thread at once, inside the block (the full suite left a temporary PNG 1 run in 3 so). So in
    the main thread the block also swaps the handlers for one that only notes the signal, and
    raises the first noted signal again once the handlers are back."""
    global _held_depth
    main = threading.current_thread() is threading.main_thread()
    previous_mask = None
    handlers: dict[int, Any] = {}
    counted = False
    try:  # a signal that acts while the block is set up still leaves everything restored
        if hasattr(signal, "pthread_sigmask"):
            previous_mask = signal.pthread_sigmask(signal.SIG_BLOCK, ENDING_SIGNALS)
        if main and _held_depth == 0:
            for signum in ENDING_SIGNALS:
                handlers[signum] = signal.signal(signum, _note_signal)
        _held_depth += main
        counted = True
        yield
    finally:
        if counted:
            _held_depth -= main
        for signum, handler in handlers.items():
            signal.signal(signum, handler)
        if previous_mask is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, previous_mask)
        if handlers and _held:
            first = _held[0]
            _held.clear()
            signal.raise_signal(first)  # its own handler runs now, as if it came just now


def _note_signal(signum: int, frame: object) -> None:
    """The handler inside `held_signals`: remember the signal for the block's end."""
    _held.append(signum)


def check_target(path: str | os.PathLike, dir_fd: int | None = None) -> bool:
    """Raise KurvError unless `path` is absent or a regular file; whether it is a read-only
    one (which replacing will say). With `dir_fd`, `path`'s name is looked up in that folder."""
    if str(path).endswith(("/", os.sep)):
        raise KurvError("names a folder (it ends with '/'), not a file", Path(path))
    path = Path(path)
    try:
        info = (os.stat(path.name, dir_fd=dir_fd, follow_symlinks=False) if dir_fd is not None
                else os.lstat(path))
    except FileNotFoundError:
        return False
    except OSError as err:
        raise KurvError(f"cannot write the file ({err.strerror or err})", path) from None
    for test, kind in _KINDS:
        if test(info.st_mode):
            raise KurvError(f"is {kind}, not a regular file: kurv writes only regular files "
                            "(remove it or choose another name)", path)
    return not info.st_mode & 0o222


class _Pending:
    """A temporary file in the destination's folder, made through one folder handle."""

    def __init__(self, path: str | os.PathLike, within: str | os.PathLike | None):
        self.path = Path(path)
        if str(path).endswith(("/", os.sep)):
            raise KurvError("names a folder (it ends with '/'), not a file", Path(path))
        self.dir_fd: int | None = None
        self.name: str | None = None
        try:
            self.dir_fd = _open_folder(self.path, within)
            self.read_only = check_target(self.path, self.dir_fd)
            with held_signals():  # the name is known as soon as the file exists
                name = f".{self.path.name}.{secrets.token_hex(4)}{self.path.suffix}"
                fd = os.open(name, os.O_WRONLY | os.O_CREAT | os.O_EXCL | os.O_CLOEXEC, 0o666,
                             dir_fd=self.dir_fd)
                self.name = name
            os.close(fd)
        except OSError as err:
            self.close()
            raise KurvError(f"cannot write the file ({err.strerror or err})", self.path) \
                from None
        except BaseException:
            self.close()
            raise

    @property
    def tmp(self) -> Path:
        """Where the writer writes: the temporary file, through the folder handle."""
        assert self.name is not None
        folder = Path(f"/proc/{os.getpid()}/fd")  # not /proc/self: a child (ffmpeg) opens it
        if folder.is_dir():
            return folder / str(self.dir_fd) / self.name
        return self.path.parent / self.name

    def commit(self) -> None:
        """Rename the temporary file into place (saying so when a read-only file goes)."""
        assert self.name is not None
        with held_signals():
            try:
                os.replace(self.name, self.path.name, src_dir_fd=self.dir_fd,
                           dst_dir_fd=self.dir_fd)
            except OSError as err:
                raise KurvError(f"cannot write the file ({err.strerror or err})",
                                self.path) from None
            self.name = None
        if self.read_only:
            say(f"kurv: warning: {KurvError('replaced a read-only file', self.path)}",
                stderr=True)

    def close(self) -> None:
        """Remove the temporary file if it is still there, and close the folder handle."""
        with held_signals():
            if self.name is not None:
                with contextlib.suppress(OSError):
                    os.unlink(self.name, dir_fd=self.dir_fd)
                self.name = None
            if self.dir_fd is not None:
                os.close(self.dir_fd)
                self.dir_fd = None


def _open_folder(path: Path, within: str | os.PathLike | None) -> int:
    """A handle on `path`'s folder, made if missing; below `within` without following links."""
    if within is None:
        folder = path.parent
        folder.mkdir(parents=True, exist_ok=True)
        return os.open(folder, os.O_RDONLY | _DIRECTORY)
    base = Path(within)
    try:
        relative = Path(os.path.normpath(path.parent.relative_to(base)))
    except ValueError:
        relative = Path("..")
    if relative.parts[:1] == ("..",):
        raise KurvError(f"leads outside the folder {base}", path)
    fd = os.open(base, os.O_RDONLY | _DIRECTORY)
    try:
        for part in relative.parts:
            if part == ".":
                continue
            with contextlib.suppress(FileExistsError):
                os.mkdir(part, 0o777, dir_fd=fd)
            try:
                inner = os.open(part, os.O_RDONLY | _DIRECTORY | os.O_NOFOLLOW, dir_fd=fd)
            except OSError:  # ELOOP or ENOTDIR: a link or a file where a folder should be
                raise KurvError(f"leads outside the folder {base} (through a symbolic link "
                                "or a file in the way)", path) from None
            os.close(fd)
            fd = inner
    except BaseException:
        os.close(fd)
        raise
    return fd


class OutputBatch:
    """Files written inside ``with OutputBatch() as batch:`` (passing ``batch=batch`` to the
    writers) are renamed into place together as the block ends, or none is (an error or a
    signal inside it)."""

    def __init__(self) -> None:
        self._pending: list[_Pending] = []

    def add(self, pending: _Pending) -> None:
        self._pending.append(pending)

    def __enter__(self) -> OutputBatch:
        return self

    def __exit__(self, kind: object, *exc: object) -> None:
        try:
            if kind is None:
                with held_signals():  # every rename, or (an error in one) the rest removed
                    for pending in self._pending:
                        pending.commit()
        finally:
            for pending in self._pending:
                pending.close()
            self._pending = []


@contextlib.contextmanager
def atomic_path(path: str | os.PathLike, *, within: str | os.PathLike | None = None,
                batch: OutputBatch | None = None) -> Iterator[Path]:
    """Yield a temporary path in `path`'s folder; on success it is renamed to `path` (at the
    end of `batch`, when given). See the module docstring for `within` and what is refused.

    Raises:
        KurvError: the file cannot be written (no such folder, no permission, disk full, not a
            regular file, outside `within`, ...).
    """
    pending: _Pending | None = _Pending(path, within)
    assert pending is not None
    try:
        yield pending.tmp
        if batch is not None:
            batch.add(pending)
            pending = None
        else:
            pending.commit()
    except OSError as err:
        raise KurvError(f"cannot write the file ({err.strerror or err})", Path(path)) from None
    finally:
        if pending is not None:
            pending.close()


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


def write_png(path: str | os.PathLike, image: np.ndarray, **where: object) -> None:
    """Write an (h, w, 3) or (h, w, 4) uint8 image as PNG, atomically (`where`: `atomic_path`'s
    within and batch)."""
    with atomic_path(path, **where) as tmp:  # type: ignore[arg-type]
        Image.fromarray(image).save(tmp, format="PNG")


def write_npy(path: str | os.PathLike, array: np.ndarray, **where: object) -> None:
    """Write an array as .npy (float32 unless it is already another dtype), atomically."""
    with atomic_path(path, **where) as tmp, open(tmp, "wb") as f:  # type: ignore[arg-type]
        np.save(f, array)


def write_text(path: str | os.PathLike, text: str, **where: object) -> None:
    """Write a text file (JSON, CSV, TOML), atomically."""
    with atomic_path(path, **where) as tmp:  # type: ignore[arg-type]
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
