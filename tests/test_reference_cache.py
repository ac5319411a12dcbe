"""The reference cache trusts nothing it reads (engine/reference/reference_cache.py): each bad
entry is built here, and each is a miss with one warning, traced again to the same result; the
cache stays within its bound (least recently used out), cleans what a killed store left, warns
instead of failing, and keys on the algorithm too."""

from __future__ import annotations

import io
import os
import subprocess
import sys
import time
import zipfile

import numpy as np
import pytest
from paths import REPO, SCENES

import kurv.engine.reference.reference_cache as reference_cache
from kurv.effects import default_config
from kurv.engine.reference.reference_ao import ReferenceSettings, compute_reference
from kurv.engine.reference.reference_cache import ReferenceCache
from kurv.engine.scene.loader import load_model
from kurv.engine.scene.scene_file import SceneFile

SIZE = (24, 18)
SPP = 8


@pytest.fixture(scope="module")
def corner():
    """The box corner (occluded where the faces meet) and its fitted camera."""
    scene = SceneFile.load(SCENES / "box_corner.toml", default_config())
    model = load_model(scene.model)
    return model, scene.resolve_camera(model, SIZE[0] / SIZE[1])


def _trace(corner, cache, spp=SPP, radius=1.0):
    model, camera = corner
    return compute_reference(model, camera, SIZE, ReferenceSettings(radius, spp), cache=cache,
                             workers=1)


def _store(tmp_path, warnings=None, **kwargs):
    return ReferenceCache(tmp_path / "cache", warn=(warnings.append if warnings is not None
                                                     else None), **kwargs)


def _rewrite(path, change):
    """The entry at `path` with its arrays passed through `change` (a dict -> dict)."""
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    out = io.BytesIO()
    np.savez(out, **change(arrays))
    path.write_bytes(out.getvalue())


def _huge_header(path, arrays):
    """An entry whose `ao` declares a 32768x32768 float32 array (4 GiB) over 4 MB of data."""
    out = io.BytesIO()
    with zipfile.ZipFile(out, "w") as archive:
        for name, array in arrays.items():
            if name == "ao":
                header = io.BytesIO()
                np.lib.format.write_array_header_1_0(
                    header, {"descr": "<f4", "fortran_order": False, "shape": (32768, 32768)})
                archive.writestr("ao.npy", header.getvalue() + bytes(4 << 20))  # magic first
            else:
                data = io.BytesIO()
                np.save(data, array)
                archive.writestr(f"{name}.npy", data.getvalue())
    path.write_bytes(out.getvalue())


BAD = {
    "a missing key": lambda a: {k: v for k, v in a.items() if k != "depth"},
    "an extra key": lambda a: {**a, "extra": np.zeros(3)},
    "a wrong shape": lambda a: {**a, "ao": a["ao"][:-1]},
    "a string dtype": lambda a: {**a, "ao": a["ao"].astype("U8")},
    "a float64 ao": lambda a: {**a, "ao": a["ao"].astype(np.float64)},
    "ao 1 everywhere": lambda a: {**a, "ao": np.ones_like(a["ao"])},
    "ao 1 where covered": lambda a: {**a, "ao": a["mask"].astype(np.float32)
                                     * np.float32(1 - 0.5 / SPP)},
    "NaN in ao": lambda a: {**a, "ao": np.where(a["mask"], np.nan, 0).astype(np.float32)},
    "ao past 1": lambda a: {**a, "ao": a["ao"] * 0 + a["mask"] * np.float32(1.5)},
    "infinite points": lambda a: {**a, "points": np.full_like(a["points"], np.inf)},
    "triangles against the mask": lambda a: {**a, "triangles": np.zeros_like(a["triangles"])},
}


@pytest.mark.parametrize("bad", list(BAD))
def test_a_bad_entry_is_a_miss_with_one_warning(tmp_path, corner, bad):
    warnings: list[str] = []
    cache = _store(tmp_path, warnings)
    first = _trace(corner, cache)
    assert not first.cached and first.ao.max() > 0  # the corner is occluded
    (path,) = (tmp_path / "cache").glob("*.npz")
    _rewrite(path, BAD[bad])
    again = _trace(corner, _store(tmp_path, warnings))
    assert not again.cached, bad
    np.testing.assert_array_equal(again.ao, first.ao)  # traced again: the true result
    assert len(warnings) == 1 and "ignored a bad reference cache entry" in warnings[0], warnings
    assert str(path) in warnings[0]
    third = _trace(corner, _store(tmp_path, warnings))  # the entry was replaced: a hit
    assert third.cached and len(warnings) == 1
    np.testing.assert_array_equal(third.ao, first.ao)


def test_a_header_declaring_4_gib_costs_nothing(tmp_path, corner):
    import tracemalloc

    warnings: list[str] = []
    cache = _store(tmp_path, warnings)
    first = _trace(corner, cache)
    (path,) = (tmp_path / "cache").glob("*.npz")
    with np.load(path) as data:
        arrays = {k: data[k] for k in data.files}
    _huge_header(path, arrays)
    tracemalloc.start()
    start = time.perf_counter()
    assert cache.load(path.stem, SIZE, SPP) is None
    seconds = time.perf_counter() - start
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert seconds < 1 and peak < 8 << 20, (seconds, peak)  # 92 s and 4.4 GB before
    assert len(warnings) == 1 and "(32768, 32768)" in warnings[0]
    assert not path.exists() and first.ao.any()


def test_a_symbolic_link_or_a_truncated_file_is_a_miss(tmp_path, corner):
    warnings: list[str] = []
    first = _trace(corner, _store(tmp_path, warnings))
    (path,) = (tmp_path / "cache").glob("*.npz")
    good = path.read_bytes()
    path.write_bytes(good[: len(good) // 2])
    assert not _trace(corner, _store(tmp_path, warnings)).cached
    (tmp_path / "elsewhere.npz").write_bytes(good)
    path.unlink()
    path.symlink_to(tmp_path / "elsewhere.npz")
    again = _trace(corner, _store(tmp_path, warnings))
    assert not again.cached and len(warnings) == 2 and "not a regular file" in warnings[1]
    np.testing.assert_array_equal(again.ao, first.ao)


def test_the_cache_stays_within_its_bound_least_recently_used_out(tmp_path, corner):
    cache = _store(tmp_path)
    radii = [1.0, 1.1, 1.2]
    for radius in radii:
        _trace(corner, cache, radius=radius)
    entries = sorted((tmp_path / "cache").glob("*.npz"), key=lambda p: p.stat().st_mtime)
    entry = entries[0].stat().st_size
    for i, path in enumerate(entries):  # distinct times, oldest first
        os.utime(path, (1000 + i, 1000 + i))
    small = _store(tmp_path, max_bytes=3 * entry + entry // 2)  # room for three
    assert _trace(corner, small, radius=1.0).cached  # the oldest, used now: the newest
    _trace(corner, small, radius=1.3)  # a fourth: the least recently used goes (radius 1.1)
    assert len(list((tmp_path / "cache").glob("*.npz"))) == 3
    assert _trace(corner, small, radius=1.0).cached and _trace(corner, small, radius=1.2).cached
    assert not _trace(corner, small, radius=1.1).cached
    warnings: list[str] = []
    tiny = _store(tmp_path, warnings, max_bytes=entry // 2)
    result = _trace(corner, tiny, radius=2.0)  # larger than the whole bound: not stored
    assert not result.cached and len(warnings) == 1 and "not cached" in warnings[0]


def test_orphaned_temporary_files_are_cleaned_on_the_next_run(tmp_path, corner):
    folder = tmp_path / "cache"
    folder.mkdir(mode=0o700)
    dead = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True).stdout.strip()
    host = reference_cache.socket.gethostname()
    orphan = folder / f".{'a' * 32}.{host}.{dead}.x1y2z3{reference_cache.TEMP_SUFFIX}"
    alive = folder / f".{'b' * 32}.{host}.{os.getpid()}.x1y2z3{reference_cache.TEMP_SUFFIX}"
    stale = folder / f".{'c' * 32}.otherhost.1.x1y2z3{reference_cache.TEMP_SUFFIX}"
    for path in (orphan, alive, stale):
        path.write_bytes(b"half an entry")
    old = time.time() - reference_cache.ORPHAN_SECONDS - 60
    os.utime(stale, (old, old))
    _trace(corner, ReferenceCache(folder))
    assert not orphan.exists() and not stale.exists()  # its process is gone; too old
    assert alive.exists()  # a store in progress (this process) is left alone


def test_a_sigkill_during_a_store_is_cleaned_by_the_next_run(tmp_path):
    # A store of 64 MiB killed while it writes: its temporary file stays, until the next run.
    folder = tmp_path / "cache"
    script = (
        "import numpy as np, sys\n"
        "from kurv.engine.reference.reference_cache import ReferenceCache\n"
        f"cache = ReferenceCache({str(folder)!r})\n"
        "np.savez = lambda f, **a: (print('writing', flush=True), sys.stdin.read())\n"
        "cache.store('k' * 32, {'ao': np.zeros(4, np.float32)})\n")
    proc = subprocess.Popen([sys.executable, "-c", script], cwd=REPO, stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True)
    assert proc.stdout.readline().strip() == "writing"
    proc.kill()
    proc.wait()
    assert len(list(folder.glob(".*"))) == 1  # what the kill left
    ReferenceCache(folder).load("0" * 32, SIZE)  # the next run
    assert list(folder.glob(".*")) == []


def test_a_cache_that_cannot_be_written_is_a_warning_not_a_lost_result(tmp_path, corner,
                                                                      monkeypatch):
    warnings: list[str] = []

    def disk_full(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(reference_cache.np, "savez", disk_full)
    result = _trace(corner, _store(tmp_path, warnings))
    assert result.ao.any() and not result.cached
    assert len(warnings) == 1 and "No space left on device" in warnings[0]
    assert "the result is kept" in warnings[0]
    assert list((tmp_path / "cache").iterdir()) == []  # no temporary file either
    monkeypatch.undo()
    (tmp_path / "file").write_text("not a folder")
    warnings.clear()
    result = _trace(corner, ReferenceCache(tmp_path / "file" / "cache", warn=warnings.append))
    assert result.ao.any() and len(warnings) == 1 and "cannot use the reference cache" in \
        warnings[0]


def test_a_cache_folder_others_may_write_to_is_not_used(tmp_path, corner):
    folder = tmp_path / "shared"
    folder.mkdir()
    folder.chmod(0o777)
    warnings: list[str] = []
    _trace(corner, ReferenceCache(folder, warn=warnings.append))
    assert len(warnings) == 1 and "others may write to it" in warnings[0]
    assert list(folder.iterdir()) == []


def test_the_key_covers_the_algorithm_model_camera_and_settings(corner, monkeypatch):
    model, camera = corner
    key = ReferenceCache.key(b"triangles", camera, SIZE, radius=1.0, spp=8)
    assert key == ReferenceCache.key(b"triangles", camera, SIZE, radius=1.0, spp=8)
    assert key != ReferenceCache.key(b"triangleZ", camera, SIZE, radius=1.0, spp=8)
    moved = type(camera)(eye=(9, 9, 9), target=camera.target, up=camera.up)
    assert key != ReferenceCache.key(b"triangles", moved, SIZE, radius=1.0, spp=8)
    assert key != ReferenceCache.key(b"triangles", camera, SIZE, radius=1.0, spp=9)
    monkeypatch.setattr(reference_cache, "ALGORITHM_VERSION", 999)  # the algorithm's hash
    assert key != ReferenceCache.key(b"triangles", camera, SIZE, radius=1.0, spp=8)


def test_the_cli_warns_in_one_line_and_scores_on_a_bad_cache(tmp_path, capsys, monkeypatch):
    import json

    from kurv.tools.cli import main

    monkeypatch.setenv("KURV_CACHE_DIR", str(tmp_path / "cache"))
    args = ["compare", str(SCENES / "box_corner.toml"), "--effects", "ssao", "--size", "24x18",
            "--spp", "8", "--json"]
    assert main([*args, str(tmp_path / "a.json")]) == 0
    capsys.readouterr()
    (path,) = (tmp_path / "cache").glob("*.npz")
    _rewrite(path, BAD["ao 1 everywhere"])  # used silently before: MAE 1.0, exit 0
    assert main([*args, str(tmp_path / "b.json")]) == 0
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and err[0].startswith("kurv: warning: ") and str(path) in err[0]
    a, b = (json.loads((tmp_path / n).read_text()) for n in ("a.json", "b.json"))
    assert a["effects"] == b["effects"]
