"""What a reference trace may cost, checked before it starts: rays, and memory.

The sample count and the image size are each bounded (`MAX_SPP`, the frame limits), but their
product was not: `kurv compare` at 5300x5300 and the default 256 spp would trace for hours, and
at 1 spp it took 6.9 GB. A trace (or a comparison of several views) is refused when its rays
pass `MAX_REFERENCE_RAYS` (the refusal says about how long it would take here) or its memory
estimate passes `MAX_REFERENCE_BYTES`.

Rays are counted over every pixel (which pixels the model covers is known only once the
primary rays are traced). Memory, per pixel: `PRIMARY_PEAK_BYTES_PER_PIXEL` while one view's
primary rays are traced and its surface found (measured: peak resident growth of 328 bytes per
pixel at 2000x2000 with every pixel covered, 205 to 226 with 40 % covered), plus
`KEPT_BYTES_PER_PIXEL` for every view kept (the hits: mask, points, normals, depth, triangle;
and the image A), plus what the caller keeps per view besides (a comparison's effect images).
"""

from __future__ import annotations

import os

from kurv.engine.errors import ParamError

MAX_REFERENCE_RAYS = 1 << 32  # pixels x spp x views of one trace or comparison (4.3e9)
MAX_REFERENCE_BYTES = 4 << 30  # memory estimate of one trace or comparison (4 GiB)
RAYS_PER_THREAD_SECOND = 4.5e6  # docs/quality.md "Cost": one thread of the development machine
PRIMARY_PEAK_BYTES_PER_PIXEL = 352  # 328 measured with every pixel covered, and a margin
KEPT_BYTES_PER_PIXEL = 1 + 24 + 24 + 8 + 8 + 4  # mask, points, normals, depth, triangle, A


def threads(workers: int | None) -> int:
    """The threads a trace runs on (`workers`, default one per core this process may use)."""
    if workers:
        return max(1, int(workers))
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def duration(seconds: float) -> str:
    """``40 s``, ``12 minutes``, ``5.2 hours``: a rough time for a message."""
    if seconds < 120:
        return f"{seconds:.0f} s"
    if seconds < 7200:
        return f"{seconds / 60:.0f} minutes"
    return f"{seconds / 3600:.1f} hours"


def check_rays(size: tuple[int, int], spp: int, views: int = 1,
               workers: int | None = None) -> None:
    """Raise ParamError (source ``spp``) when `views` traces of `size` at `spp` rays per pixel
    pass `MAX_REFERENCE_RAYS`; the message says about how long they would take here."""
    w, h = size
    rays = w * h * spp * views
    if rays <= MAX_REFERENCE_RAYS:
        return
    seconds = rays / (RAYS_PER_THREAD_SECOND * threads(workers))
    what = f"{w}x{h} pixels x {spp} spp" + (f" x {views} views" if views > 1 else "")
    raise ParamError(f"{what} is {rays:.3g} rays, about {duration(seconds)} of tracing on "
                     f"{threads(workers)} threads at {RAYS_PER_THREAD_SECOND / 1e6:g} Mrays/s "
                     f"each; a reference traces at most {MAX_REFERENCE_RAYS:.3g} "
                     "(MAX_REFERENCE_RAYS): lower the spp or the size", "spp")


def reference_bytes(size: tuple[int, int], views: int = 1, kept_per_pixel: int = 0) -> int:
    """Memory estimate of tracing `views` references of `size` and keeping them all, with
    `kept_per_pixel` more bytes per pixel and view kept by the caller."""
    pixels = size[0] * size[1]
    return pixels * (PRIMARY_PEAK_BYTES_PER_PIXEL
                     + views * (KEPT_BYTES_PER_PIXEL + kept_per_pixel))


def check_memory(size: tuple[int, int], views: int = 1, kept_per_pixel: int = 0,
                 source: str = "size") -> None:
    """Raise ParamError (naming `source`) when `reference_bytes` passes `MAX_REFERENCE_BYTES`."""
    needed = reference_bytes(size, views, kept_per_pixel)
    if needed > MAX_REFERENCE_BYTES:
        w, h = size
        what = f"{w}x{h}" + (f" in {views} views" if views > 1 else "")
        raise ParamError(f"the reference at {what} needs about {needed / 2**20:.0f} MiB of "
                         f"memory, more than the {MAX_REFERENCE_BYTES >> 20} MiB kurv allows "
                         "(MAX_REFERENCE_BYTES); choose a smaller size"
                         + (" or fewer views" if views > 1 else ""), source)
