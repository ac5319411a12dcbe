"""The ray-traced reference AO: the ground truth every AO effect is measured against.

Definition (the ground truth XeGTAO is validated against; docs/quality.md): for the
surface point P seen through each pixel centre, with its geometric normal N turned towards the
camera, A = the fraction of `spp` hemisphere rays around N that hit any triangle within `radius`
world units. With cosine-weighted rays (the default) this estimates the cosine occlusion
A_c = 1 - (1/pi) int V(w) cos(theta) dw; with uniform rays the solid-angle occlusion
A_u = 1 - (1/2pi) int V(w) dw. V is binary visibility within the radius; there is no falloff.

Rays start `surface_offsets` above P (a few float32 ulps of the local coordinates), and the
directions come from engine/reference/hemisphere.py (a digitally shifted Sobol' net per pixel).
The estimate's standard error is at most about sqrt(A (1 - A) / spp), the value of independent
samples; the net's stratification makes it smaller in practice. Pixels are traced in chunks of
about 2^19 rays (bounded memory) on a pool of threads, one per core: embreex releases the GIL
while Embree traces, so threads scale without the start-up, copies and BVH rebuilds of worker
processes (benchmarks/reference_throughput.py measures all three). Results are cached on disk
(engine/reference/reference_cache.py).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass

import numpy as np

from kurv.engine.errors import ParamError
from kurv.engine.reference import DEFAULT_SPP
from kurv.engine.reference.budget import check_memory, check_rays
from kurv.engine.reference.hemisphere import WEIGHTINGS, hemisphere_directions, sobol_net
from kurv.engine.reference.raytrace import (
    RayScene,
    SurfaceHits,
    Triangles,
    primary_hits,
    surface_offsets,
)
from kurv.engine.reference.reference_cache import ReferenceCache
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.model import Scene

MAX_SPP = 65535  # occluded-ray counts are stored as uint16
RAYS_PER_CHUNK = 1 << 19
SEED = 0x6B757276  # "kurv", selects the per-pixel shifts (changing it: bump ALGORITHM_VERSION)


@dataclass(frozen=True)
class ReferenceSettings:
    """What the reference computes.

    Attributes:
        radius: ray length, world units (the AO radius of every effect).
        spp: rays per pixel.
        weighting: "cosine" (the ground truth) or "uniform" (solid angle).
    """

    radius: float
    spp: int = DEFAULT_SPP
    weighting: str = "cosine"

    def check(self) -> None:
        """Raise ParamError for settings that cannot be computed."""
        if not (math.isfinite(self.radius) and self.radius > 0):
            raise ParamError(f"the reference radius must be a positive number of world units, "
                             f"got {self.radius:g}", "radius")
        if not 1 <= self.spp <= MAX_SPP:
            raise ParamError(f"the reference spp must be 1 to {MAX_SPP}, got "
                             f"{self.spp}", "spp")
        if self.weighting not in WEIGHTINGS:
            raise ParamError(f"weighting must be one of {', '.join(WEIGHTINGS)}, "
                             f"not '{self.weighting}'", "weighting")


@dataclass
class ReferenceAO:
    """A reference image and the geometry it was traced from.

    Attributes:
        ao: (h, w) float32 occlusion A in [0, 1], row 0 at the top; 0 where nothing is hit.
        hits: the visible points, geometric normals and depths (engine/reference/raytrace.py).
        settings: radius, spp and weighting.
        rays: hemisphere rays traced (0 when the result came from the cache).
        seconds: wall time of the computation (or of the cache read).
        cached: True when the result was read from the cache.
    """

    ao: np.ndarray
    hits: SurfaceHits
    settings: ReferenceSettings
    rays: int = 0
    seconds: float = 0.0
    cached: bool = False

    def standard_error(self) -> np.ndarray:
        """Per-pixel standard error of independent samples, sqrt(A (1 - A) / spp)."""
        return np.sqrt(self.ao * (1 - self.ao) / self.settings.spp).astype(np.float32)

    @property
    def rays_per_second(self) -> float:
        """Tracing rate of the computation (0 for a cached result)."""
        return self.rays / self.seconds if self.rays and self.seconds > 0 else 0.0


def occlusion_counts(scene: RayScene, points: np.ndarray, normals: np.ndarray,
                     pixel_ids: np.ndarray, net: np.ndarray, radius: float, weighting: str,
                     offset: np.ndarray | float) -> np.ndarray:
    """How many of each pixel's hemisphere rays are blocked within `radius` (uint16, (n,)).

    `offset` is how far each ray starts above its point along the normal (per point, or one
    value for all), world units.
    """
    spp = len(net)
    directions = hemisphere_directions(normals, pixel_ids, net, weighting, SEED)
    start = points + np.reshape(offset, (-1, 1)) * normals
    origins = np.repeat(start.astype(np.float32), spp, axis=0)
    blocked = scene.occluded(origins, directions.reshape(-1, 3), radius)
    return blocked.reshape(-1, spp).sum(axis=1).astype(np.uint16)


def default_workers() -> int:
    """One thread per core this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not on Linux
        return os.cpu_count() or 1


def trace_occlusion(scene: RayScene, hits: SurfaceHits, settings: ReferenceSettings,
                    workers: int | None = None,
                    on_chunk: Callable[[int, int], None] | None = None,
                    offsets: np.ndarray | None = None) -> np.ndarray:
    """The reference image: the occluded fraction of each visible pixel's rays, (h, w) float32.

    Args:
        scene: the triangles.
        hits: the visible surface (from `primary_hits`).
        settings: radius, spp, weighting.
        workers: threads to trace with (default: one per core); 1 traces in this thread.
        on_chunk: called with (pixels done, pixels in all) after each chunk, for progress.
        offsets: how far each covered pixel's rays start above its point (world units, in the
            order of ``hits.mask``'s True entries); default `surface_offsets`.
    """
    ids = np.flatnonzero(hits.mask.ravel())
    points = hits.points.reshape(-1, 3)[ids]
    normals = hits.normals.reshape(-1, 3)[ids]
    if offsets is None:
        offsets = surface_offsets(scene, points, hits.triangles.ravel()[ids])
    net = sobol_net(settings.spp)
    per_chunk = max(1, RAYS_PER_CHUNK // settings.spp)
    chunks = [slice(i, min(i + per_chunk, len(ids))) for i in range(0, len(ids), per_chunk)]

    def trace(part: slice) -> tuple[slice, np.ndarray]:
        return part, occlusion_counts(scene, points[part], normals[part], ids[part], net,
                                      settings.radius, settings.weighting, offsets[part])

    counts = np.zeros(len(ids), dtype=np.uint16)
    workers = max(1, min(workers or default_workers(), len(chunks)))
    with ThreadPoolExecutor(workers) as pool:
        for part, result in pool.map(trace, chunks):
            counts[part] = result
            if on_chunk:
                on_chunk(part.stop, len(ids))
    ao = np.zeros(hits.mask.size, dtype=np.float32)
    ao[ids] = counts / np.float32(settings.spp)
    return ao.reshape(hits.mask.shape)


def reference_key(triangles: Triangles, camera: Camera, size: tuple[int, int],
                  settings: ReferenceSettings) -> str:
    """The reference cache's key of these triangles, view and settings."""
    return ReferenceCache.key(triangles.corner_chunks(), camera, size, radius=settings.radius,
                              spp=settings.spp, weighting=settings.weighting)


def compute_reference(
    scene: Scene | Triangles,
    camera: Camera,
    size: tuple[int, int],
    settings: ReferenceSettings,
    *,
    workers: int | None = None,
    cache: ReferenceCache | None = None,
    on_chunk: Callable[[int, int], None] | None = None,
) -> ReferenceAO:
    """The reference AO of `scene` seen by `camera` at pixel `size`, from `cache` if it has it.

    Args:
        scene: the world-space scene the rasteriser draws (or its merged triangles).
        camera: the view (the same Camera the renderer uses).
        size: (width, height) in pixels.
        settings: radius, spp and weighting (checked; ParamError when invalid).
        workers: threads to trace with (default: one per core).
        cache: where to look for and store the result; None computes without caching.
        on_chunk: progress callback, (pixels done, pixels in all).
    """
    settings.check()
    check_rays(size, settings.spp, workers=workers)  # before any work: rays and memory
    check_memory(size)
    start = time.perf_counter()
    triangles = scene if isinstance(scene, Triangles) else Triangles.from_scene(scene)
    key = None
    if cache is not None:  # hashed before the BVH is built: a cache hit needs no BVH
        key = reference_key(triangles, camera, size, settings)
        stored = cache.load(key, size, settings.spp)
        if stored is not None:
            hits = SurfaceHits(**{k: stored[k] for k in SurfaceHits.__dataclass_fields__})
            return ReferenceAO(stored["ao"], hits, settings, seconds=time.perf_counter() - start,
                               cached=True)
    ray_scene = RayScene.from_scene(triangles)
    hits = primary_hits(ray_scene, camera, size)
    ao = trace_occlusion(ray_scene, hits, settings, workers, on_chunk)
    result = ReferenceAO(ao, hits, settings, rays=int(hits.mask.sum()) * settings.spp,
                         seconds=time.perf_counter() - start)
    if cache is not None and key is not None:  # a failure to store is a warning, not an error
        cache.store(key, {"ao": ao, **vars(hits)})
    return result
