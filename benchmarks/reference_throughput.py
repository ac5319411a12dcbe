"""Benchmark: how fast the ray-traced reference AO traces, on one thread, threads and processes.

For one scene, size, radius and sample count: the primary rays, then the hemisphere rays three
ways (the same chunks, the same results): on one thread, on the thread pool that
`engine.reference_ao.trace_occlusion` uses (embreex releases the GIL while Embree traces), and on
a pool of spawned worker processes, each with its own copy of the BVH (the alternative it was
measured against), in turn, `--repeat` times. Each line gives the
median wall time, the rays per second, and the CPU that other processes used meanwhile (from
/proc/stat, median of the runs), because the machine may be shared.

Run: ``python -m benchmarks.reference_throughput [SCENE] [--size 640x480] [--spp 256]
[--radius R] [--workers 2] [--repeat 3]``.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context

import numpy as np
from rich.console import Console
from rich.table import Table

from kurv.effects import default_config
from kurv.effects.frame_settings import ao_radius
from kurv.engine.config import parse_size
from kurv.engine.reference.hemisphere import sobol_net
from kurv.engine.reference.raytrace import RayScene, primary_hits, surface_offsets
from kurv.engine.reference.reference_ao import (
    RAYS_PER_CHUNK,
    ReferenceSettings,
    default_workers,
    occlusion_counts,
    trace_occlusion,
)
from kurv.engine.scene.loader import load_model
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.options import default_scene


def _busy_seconds() -> float:
    """CPU seconds all processes have used since boot (user, nice, system, irq, softirq)."""
    with open("/proc/stat") as f:
        fields = [int(v) for v in f.readline().split()[1:8]]
    busy = fields[0] + fields[1] + fields[2] + fields[5] + fields[6]
    return busy / os.sysconf("SC_CLK_TCK")


def _own_seconds() -> float:
    """CPU seconds this process and its finished children have used."""
    return sum(resource.getrusage(who).ru_utime + resource.getrusage(who).ru_stime
               for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN))


def _timed(run):
    busy, own, start = _busy_seconds(), _own_seconds(), time.perf_counter()
    result = run()
    wall = time.perf_counter() - start
    others = (_busy_seconds() - busy) - (_own_seconds() - own)
    return result, wall, max(0.0, others / wall)


_worker_scene: RayScene | None = None


def _start_worker(vertices: np.ndarray, faces: np.ndarray) -> None:
    global _worker_scene
    _worker_scene = RayScene(vertices, faces)


def _worker_counts(*args) -> np.ndarray:
    return occlusion_counts(_worker_scene, *args)


def _processes(scene, hits, settings, workers):
    """trace_occlusion's work on spawned processes (spawn: the parent may hold a GL context)."""
    ids = np.flatnonzero(hits.mask.ravel())
    points, normals = hits.points.reshape(-1, 3)[ids], hits.normals.reshape(-1, 3)[ids]
    net, per = sobol_net(settings.spp), max(1, RAYS_PER_CHUNK // settings.spp)
    parts = [slice(i, i + per) for i in range(0, len(ids), per)]
    offsets = surface_offsets(scene, points, hits.triangles.ravel()[ids])
    args = (net, settings.radius, settings.weighting)
    with ProcessPoolExecutor(workers, mp_context=get_context("spawn"), initializer=_start_worker,
                             initargs=(scene.vertices, scene.faces)) as pool:
        counts = list(pool.map(_worker_counts, *zip(*[(points[p], normals[p], ids[p], *args,
                                                       offsets[p])
                                                      for p in parts], strict=True)))
    ao = np.zeros(hits.mask.size, dtype=np.float32)
    ao[ids] = np.concatenate(counts) / np.float32(settings.spp)
    return ao.reshape(hits.mask.shape)


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark and print its table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scene", nargs="?", default=str(default_scene()))
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--spp", type=int, default=256)
    parser.add_argument("--radius", type=float)
    parser.add_argument("--workers", type=int, default=default_workers())
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args(argv)
    size = parse_size(args.size)
    scene_file = SceneFile.load(args.scene, default_config())
    model = load_model(scene_file.model)
    camera = scene_file.resolve_camera(model, size[0] / size[1])
    radius = args.radius or ao_radius(scene_file.config, model.rest_radius)
    settings = ReferenceSettings(radius, args.spp)
    sobol_net(1)  # scipy.stats loads once, outside the timings

    (scene, build, _) = _timed(lambda: RayScene.from_scene(model))
    hits, primary, _ = _timed(lambda: primary_hits(scene, camera, size))
    rays = int(hits.mask.sum()) * args.spp
    table = Table(title=f"{scene_file.name} {size[0]}x{size[1]}, {model.triangle_count} "
                  f"triangles, {hits.mask.sum()} pixels x {args.spp} spp = {rays / 1e6:.1f} M "
                  f"rays, radius {radius:g}; BVH {build:.2f} s, primary rays {primary:.2f} s")
    for column in ("mode", "seconds", "Mrays/s", "other processes (cores)"):
        table.add_column(column, justify="right" if column != "mode" else "left")
    runs = {
        "1 thread": lambda: trace_occlusion(scene, hits, settings, workers=1),
        f"{args.workers} threads": lambda: trace_occlusion(scene, hits, settings,
                                                           workers=args.workers),
        f"{args.workers} processes": lambda: _processes(scene, hits, settings, args.workers),
    }
    images, walls, loads = [], {m: [] for m in runs}, {m: [] for m in runs}
    for _ in range(args.repeat):  # interleaved, so that a burst of other work hits every mode
        for mode, run in runs.items():
            ao, wall, others = _timed(run)
            images.append(ao)
            walls[mode].append(wall)
            loads[mode].append(others)
    for mode in runs:
        wall = statistics.median(walls[mode])
        table.add_row(mode, f"{wall:.2f}", f"{rays / wall / 1e6:.2f}",
                      f"{statistics.median(loads[mode]):.2f}")
    Console().print(table)
    same = all(np.array_equal(images[0], im) for im in images[1:])
    print(f"identical results: {same}; load average {os.getloadavg()[0]:.2f}")
    return 0 if same else 1


if __name__ == "__main__":
    raise SystemExit(main())
