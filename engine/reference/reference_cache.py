"""The on-disk cache of ray-traced reference AO images, which trusts nothing it reads.

A reference at 640x480 and 256 spp costs tens of seconds; comparing several effects against it, or
re-running a comparison, should not. Each result is one ``.npz`` file (uncompressed) named by a
SHA-256 over everything it depends on: the triangles traced (their world-space corner positions,
so the same geometry from another file name hits, and any edit to the model misses), the camera,
the image size, the radius, the sample count, the weighting, and the algorithm: a hash of the
source of the modules that compute it (`ALGORITHM_MODULES`) with `ALGORITHM_VERSION`, so that
any change to the sampling or the geometry code misses.

What it promises (docs/reliability.md):

* **Nothing read is trusted.** An entry is used only if it is a regular file whose members are
  exactly `FIELDS`, each with the dtype and the shape of the requested size, as read from the
  ``.npy`` headers inside the archive before any array is loaded (a 4 MB file declaring a 4 GiB
  array costs nothing), with the file sizes those headers imply; then its values are checked:
  A finite, a multiple of 1 / spp in [0, 1], and 0 wherever the mask says no surface; points,
  normals and depths finite; triangle indices -1 exactly where nothing is hit. Anything else is
  a miss with one warning line naming the file, which is deleted (it is traced again and
  replaced).
* **Bounded.** The entries take at most `max_bytes` (`MAX_CACHE_BYTES`, or
  ``$KURV_CACHE_MAX_MIB``); after each store the least recently used entries (a hit refreshes an
  entry's time) are deleted until the rest fit. A result larger than the bound is not stored.
* **Atomic.** An entry is written to a temporary file named with this host and process id, then
  renamed into place; a temporary file whose process is gone (a SIGKILL during a store) is
  deleted by the next run, and any older than `ORPHAN_SECONDS`.
* **A cache never loses a result.** A failure to read, write or clean the cache is one warning
  line; the command goes on with the result it traced.
* **Private.** The folder is made readable by its owner alone (0700); a folder that belongs to
  another user or that others may write to is not used (one warning), so nobody else can plant
  an entry under a predictable key.

Location: ``$KURV_CACHE_DIR`` if set, else ``$XDG_CACHE_HOME/kurv/reference``, else
``~/.cache/kurv/reference``. Deleting the folder is always safe.
"""

from __future__ import annotations

import hashlib
import io
import json
import os
import socket
import stat
import tempfile
import time
import zipfile
from collections.abc import Callable, Iterable
from pathlib import Path
from typing import Any

import numpy as np

from kurv.engine.errors import KurvError, say
from kurv.engine.output import held_signals
from kurv.engine.params import to_dict
from kurv.engine.scene.camera import Camera

ALGORITHM_VERSION = 3  # 2: float64 camera rays, ray offsets of a few ulps; 3: validated entries
ALGORITHM_MODULES = ("hemisphere.py", "raytrace.py", "reference_ao.py")  # their source is hashed
CACHE_ENV = "KURV_CACHE_DIR"
MAX_BYTES_ENV = "KURV_CACHE_MAX_MIB"
MAX_CACHE_BYTES = 4 << 30  # what the entries may take together, by default (4 GiB)
ORPHAN_SECONDS = 24 * 3600  # a temporary file this old is deleted whoever made it
TEMP_SUFFIX = ".tmp"
# name -> (dtype, channels after (h, w)): what compute_reference stores (SurfaceHits and A).
FIELDS: dict[str, tuple[str, tuple[int, ...]]] = {
    "ao": ("<f4", ()), "mask": ("|b1", ()), "points": ("<f8", (3,)), "normals": ("<f8", (3,)),
    "depth": ("<f8", ()), "triangles": ("<i8", ()),
}
MAX_NPY_HEADER = 4096  # bytes of a member's .npy header read before deciding (numpy's are 128)


def default_cache_dir() -> Path:
    """Where reference images are cached (see the module docstring)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "kurv" / "reference"


def default_max_bytes() -> int:
    """`MAX_CACHE_BYTES`, or ``$KURV_CACHE_MAX_MIB`` MiB when that is a whole number."""
    text = os.environ.get(MAX_BYTES_ENV, "")
    return int(text) << 20 if text.isdigit() else MAX_CACHE_BYTES


def algorithm_hash() -> str:
    """SHA-256 over `ALGORITHM_VERSION` and the source of `ALGORITHM_MODULES`."""
    digest = hashlib.sha256(str(ALGORITHM_VERSION).encode())
    folder = Path(__file__).parent
    for name in ALGORITHM_MODULES:
        digest.update((folder / name).read_bytes())
    return digest.hexdigest()


def _warn_stderr(line: str) -> None:
    say(f"kurv: warning: {line}", stderr=True)


class BadEntryError(Exception):
    """A cache file that is not a valid entry for the request (the reason is the message)."""


class ReferenceCache:
    """Stores and finds reference results by key (see the module docstring).

    Args:
        root: the cache folder; by default `default_cache_dir()`.
        max_bytes: what the entries may take together; by default `default_max_bytes()`.
        warn: called with each warning line (default: printed to stderr as ``kurv: warning:``).
    """

    def __init__(self, root: str | os.PathLike | None = None, max_bytes: int | None = None,
                 warn: Callable[[str], None] | None = None):
        self.root = Path(root) if root is not None else default_cache_dir()
        self.max_bytes = default_max_bytes() if max_bytes is None else int(max_bytes)
        self.warn = warn or _warn_stderr
        self._usable: bool | None = None  # decided on first use (`_ready`)

    @staticmethod
    def key(geometry: bytes | Iterable[bytes], camera: Camera, size: tuple[int, int],
            **settings: Any) -> str:
        """The key of a result: a hex digest over the algorithm, the geometry (bytes, or its
        pieces in order: the same digest), camera, size and settings."""
        digest = hashlib.sha256()
        for piece in [geometry] if isinstance(geometry, bytes | bytearray) else geometry:
            digest.update(piece)
        described = {
            "algorithm": algorithm_hash(),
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

    # -- reading -----------------------------------------------------------------------------

    def load(self, key: str, size: tuple[int, int] | None = None,
             spp: int | None = None) -> dict[str, np.ndarray] | None:
        """The arrays stored under `key` for an image of `size` (width, height; default: the
        size the entry's ``ao`` declares, every other array checked against it) traced with
        `spp` rays per pixel (default: not checked), or None: no entry, or a bad one (one
        warning; it is deleted)."""
        path = self.path(key)
        if not self._ready() or not os.path.lexists(path):
            return None
        try:
            arrays = _read_entry(path, size, spp)
        except BadEntryError as bad:
            self._discard(path, str(bad))
            return None
        except OSError as err:
            self.warn(str(KurvError(f"cannot read the reference cache entry "
                                    f"({err.strerror or err}); tracing again", path)))
            return None
        try:
            os.utime(path)  # least recently used: a hit is a use
        except OSError:
            pass
        return arrays

    def _discard(self, path: Path, reason: str) -> None:
        self.warn(str(KurvError(f"ignored a bad reference cache entry ({reason}); tracing "
                                "again", path)))
        try:
            path.unlink()
        except OSError:
            pass

    # -- writing -----------------------------------------------------------------------------

    def store(self, key: str, arrays: dict[str, np.ndarray]) -> Path | None:
        """Store `arrays` under `key` (atomically), then evict down to `max_bytes`; the file
        written, or None when it could not be (one warning: the caller keeps its result)."""
        nbytes = sum(a.nbytes for a in arrays.values())
        if not self._ready():
            return None
        if nbytes > self.max_bytes:
            self.warn(str(KurvError(f"the reference takes {nbytes >> 20} MiB, more than the "
                                    f"cache's {self.max_bytes >> 20} MiB ({MAX_BYTES_ENV}): "
                                    "not cached", self.root)))
            return None
        path = self.path(key)
        tmp = None
        try:
            with held_signals():  # no Ctrl-C between making the file and knowing its name
                fd, tmp = tempfile.mkstemp(prefix=f".{key}.{_owner_tag()}.", suffix=TEMP_SUFFIX,
                                           dir=self.root)
            with os.fdopen(fd, "wb") as f:
                np.savez(f, **arrays)  # type: ignore[arg-type]  # numpy's stub: allow_pickle
            os.replace(tmp, path)
            tmp = None
        except OSError as err:
            self.warn(str(KurvError(f"cannot store the reference in the cache "
                                    f"({err.strerror or err}); the result is kept, not cached",
                                    self.root)))
            return None
        finally:
            if tmp is not None:
                with held_signals():
                    _unlink_quietly(Path(tmp))
        self._evict(keep=path)
        return path

    def _evict(self, keep: Path) -> None:
        """Delete the least recently used entries until the rest fit in `max_bytes`."""
        try:
            entries = []
            for entry in os.scandir(self.root):
                if entry.name.endswith(".npz") and entry.is_file(follow_symlinks=False):
                    info = entry.stat(follow_symlinks=False)
                    entries.append((info.st_mtime, info.st_size, Path(entry.path)))
        except OSError:
            return
        total = sum(size for _, size, _ in entries)
        for _, size, path in sorted(entries):
            if total <= self.max_bytes:
                break
            if path != keep:
                _unlink_quietly(path)
                total -= size

    # -- the folder --------------------------------------------------------------------------

    def _ready(self) -> bool:
        """Whether the folder may be used (made 0700 if missing; once per cache object, with
        the orphaned temporary files of earlier runs deleted)."""
        if self._usable is None:
            self._usable = self._check_folder()
            if self._usable:
                self._clean_orphans()
        return self._usable

    def _check_folder(self) -> bool:
        try:
            self.root.mkdir(mode=0o700, parents=True, exist_ok=True)
            info = self.root.stat()
        except OSError as err:
            self.warn(str(KurvError(f"cannot use the reference cache ({err.strerror or err}); "
                                    "tracing without it", self.root)))
            return False
        if not stat.S_ISDIR(info.st_mode):
            self.warn(str(KurvError("the reference cache is not a folder; tracing without it",
                                    self.root)))
            return False
        if hasattr(os, "getuid") and (info.st_uid != os.getuid() or info.st_mode & 0o022):
            self.warn(str(KurvError("the reference cache belongs to another user or others may "
                                    "write to it; not used (make it yours, mode 0700, or set "
                                    f"{CACHE_ENV})", self.root)))
            return False
        return True

    def _clean_orphans(self) -> None:
        """Delete temporary files of stores that never finished: their process is gone, or
        they are older than `ORPHAN_SECONDS`."""
        host = socket.gethostname()
        now = time.time()
        try:
            names = [e for e in os.scandir(self.root) if e.name.startswith(".")
                     and e.name.endswith(TEMP_SUFFIX)]
            for entry in names:
                parts = entry.name.split(".")  # "", key, host..., pid, random + suffix
                pid = parts[-3] if len(parts) >= 5 else ""
                same_host = ".".join(parts[2:-3]) == host
                old = now - entry.stat(follow_symlinks=False).st_mtime > ORPHAN_SECONDS
                if old or (same_host and pid.isdigit() and not _alive(int(pid))):
                    _unlink_quietly(Path(entry.path))
        except OSError:
            pass


def _owner_tag() -> str:
    """``HOST.PID``: who writes a temporary file (`_clean_orphans` reads it back)."""
    return f"{socket.gethostname()}.{os.getpid()}"


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except OSError:  # e.g. another user's process: alive
        return True
    return True


def _unlink_quietly(path: Path) -> None:
    try:
        path.unlink()
    except OSError:
        pass


def _read_entry(path: Path, size: tuple[int, int] | None,
                spp: int | None) -> dict[str, np.ndarray]:
    """The arrays of the entry at `path`, checked (module docstring); BadEntryError when wrong."""
    info = os.lstat(path)
    if not stat.S_ISREG(info.st_mode):
        raise BadEntryError("not a regular file")
    try:
        with zipfile.ZipFile(path) as archive:
            members = {m.filename.removesuffix(".npy"): m for m in archive.infolist()}
            if sorted(members) != sorted(FIELDS):
                raise BadEntryError(f"its arrays are {sorted(members)[:8]}, not {sorted(FIELDS)}")
            if size is None:  # the size the image declares (checked like the rest below)
                shape = _header(archive, members["ao"], "ao")[0]
                if len(shape) != 2:
                    raise BadEntryError(f"ao is {shape}, not an image")
                size = (shape[1], shape[0])
            w, h = size
            for name, (dtype, channels) in FIELDS.items():
                _check_member(archive, members[name], name, np.dtype(dtype), (h, w, *channels))
            arrays = {name: _load_member(archive, members[name]) for name in FIELDS}
    except (zipfile.BadZipFile, ValueError, EOFError, KeyError, NotImplementedError) as err:
        raise BadEntryError(f"not a readable archive: {err}") from None
    _check_values(arrays, spp)
    return arrays


def _check_member(archive: zipfile.ZipFile, member: zipfile.ZipInfo, name: str,
                  dtype: np.dtype, shape: tuple[int, ...]) -> None:
    """The member's .npy header says `dtype` and `shape`, and its size is what that implies."""
    got_shape, fortran, got_dtype, header_bytes = _header(archive, member, name)
    if got_dtype != dtype or got_shape != shape or fortran:
        raise BadEntryError(f"{name} is {got_dtype} {got_shape}, not {dtype} {shape}")
    expected = header_bytes + int(np.prod(shape)) * dtype.itemsize
    if member.file_size != expected:
        raise BadEntryError(f"{name} takes {member.file_size} bytes, not the {expected} its header "
                       "declares")


def _header(archive: zipfile.ZipFile, member: zipfile.ZipInfo,
            name: str) -> tuple[tuple[int, ...], bool, np.dtype, int]:
    """A member's .npy header, read alone: (shape, Fortran order, dtype, header bytes)."""
    with archive.open(member) as f:
        header = io.BytesIO(f.read(MAX_NPY_HEADER))
    try:
        version = np.lib.format.read_magic(header)
        read = (np.lib.format.read_array_header_1_0 if version == (1, 0)
                else np.lib.format.read_array_header_2_0)
        shape, fortran, dtype = read(header, max_header_size=MAX_NPY_HEADER)
    except (ValueError, SyntaxError) as err:
        raise BadEntryError(f"{name}: not a .npy array ({err})") from None
    return tuple(shape), bool(fortran), dtype, header.tell()


def _load_member(archive: zipfile.ZipFile, member: zipfile.ZipInfo) -> np.ndarray:
    with archive.open(member) as f:
        return np.lib.format.read_array(f, allow_pickle=False)


def _check_values(arrays: dict[str, np.ndarray], spp: int | None) -> None:
    """The entry's values make sense (module docstring)."""
    ao, mask, triangles = arrays["ao"], arrays["mask"], arrays["triangles"]
    if not np.isfinite(ao).all() or ao.min(initial=0) < 0 or ao.max(initial=0) > 1:
        raise BadEntryError("ao has values outside [0, 1] or not finite")
    if ao[~mask].any():
        raise BadEntryError("ao is not 0 where nothing is hit")
    if spp is not None:
        counts = ao.astype(np.float64) * spp
        if np.abs(counts - np.round(counts)).max(initial=0) > 1e-3:
            raise BadEntryError(f"ao is not a count of {spp} rays per pixel")
    for name in ("points", "normals", "depth"):
        if not np.isfinite(arrays[name]).all():
            raise BadEntryError(f"{name} has values that are not finite")
    if ((triangles < 0) != ~mask).any() or triangles.min(initial=-1) < -1:
        raise BadEntryError("triangles and mask disagree")
