"""Writing results atomically: a file appears complete or not at all, where it was checked.

Each writer renders into a temporary file in the destination folder and renames it into place,
so a failure (bad input found late, a full disk, Ctrl-C) never leaves a partial output file.
A missing destination folder is made (`make_folder` tells whether it had to be).

* **One folder handle.** The destination folder is opened once; the target is checked, the
  temporary file made and renamed through that handle (``dir_fd``; the writer gets a
  ``/proc/self/fd`` path into it), so a folder swapped for a symbolic link meanwhile cannot send
  the file elsewhere. With `within` (a scene file's ``output``), the folders below `within` are
  opened one by one without following symbolic links: the file lands inside `within` or not at
  all.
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
from collections.abc import Iterator
from pathlib import Path

import numpy as np
from PIL import Image

from kurv.engine.errors import KurvError, say

ENDING_SIGNALS = tuple(getattr(signal, name) for name in ("SIGINT", "SIGTERM", "SIGHUP")
                       if hasattr(signal, name))
PROC_FD = Path("/proc/self/fd")  # Linux: a path through an open folder handle
_DIRECTORY = getattr(os, "O_DIRECTORY", 0) | getattr(os, "O_CLOEXEC", 0)
_KINDS = ((stat.S_ISLNK, "a symbolic link"), (stat.S_ISDIR, "a folder"),
          (stat.S_ISFIFO, "a named pipe (FIFO)"), (stat.S_ISCHR, "a device"),
          (stat.S_ISBLK, "a device"), (stat.S_ISSOCK, "a socket"))


@contextlib.contextmanager
def held_signals() -> Iterator[None]:
    """Ctrl-C, SIGTERM and SIGHUP wait while this block runs (they are blocked, then delivered
    as it ends), so that a temporary file is made and its name kept, or removed, as one step:
    a signal between ``mkstemp`` creating the file and the name reaching the variable that the
    clean-up reads left a 0-byte temporary file behind."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    previous = signal.pthread_sigmask(signal.SIG_BLOCK, ENDING_SIGNALS)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, previous)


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
        if PROC_FD.is_dir():
            return PROC_FD / str(self.dir_fd) / self.name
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


def write_gif(path: str | os.PathLike, frames: list[np.ndarray], frame_ms: float,
              **where: object) -> None:
    """Write (h, w, 3) uint8 frames as an animated GIF that loops (Pillow), atomically; each
    frame shows for `frame_ms` milliseconds (GIF keeps hundredths of a second)."""
    images = [Image.fromarray(f) for f in frames]
    with atomic_path(path, **where) as tmp:  # type: ignore[arg-type]
        images[0].save(tmp, format="GIF", save_all=True, append_images=images[1:],
                       duration=max(20, round(frame_ms)), loop=0)
