"""How far the reference's AO rays start above the surface, and what it does to the mean AO.

The reference traces every hemisphere ray from a point moved a little along the normal, so
that float32 rounding cannot make the ray hit the triangle it starts on. Too large an offset
hides occlusion from neighbouring triangles closer than the offset (a negative bias); too small
a one lets rays hit their own triangle (a positive one). This traces the same pixels with the
same rays (the same Sobol' shifts, so the differences are paired, nearly free of noise) with:

* ``extent``: the old rule, 1e-5 of the scene's extent for every point;
* ``ulps x K``: `engine.raytrace.surface_offsets` (OFFSET_ULPS float32 ulps of the local
  coordinates) scaled by K = 1/4, 1 (what the reference uses) and 4.

If the mean AO no longer moves between K = 1/4 and 4 while the old rule sits below, the offset's
bias is gone to the precision shown. Each row gives the mean AO over the covered pixels, its
paired difference from ``ulps x 1`` (with the standard error of that mean difference), and the
fraction of pixels whose value changed.

Run: ``python -m benchmarks.reference_offset_bias [SCENE ...] [--size 320x240] [--spp 1024]``
(default: the dragon and Sponza scenes at their scene files' AO radius).
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from kurv.effects import default_config
from kurv.engine.config import parse_size
from kurv.engine.reference.raytrace import RayScene, primary_hits, surface_offsets
from kurv.engine.reference.reference_ao import ReferenceSettings, trace_occlusion
from kurv.engine.scene.loader import load_model
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.options import bundled_scenes


def rows(path, size, spp):
    """(label, mean offset, mean AO, paired difference, its SE, changed fraction) per rule."""
    scene_file = SceneFile.load(path, default_config())
    model = load_model(scene_file.model)
    camera = scene_file.resolve_camera(model, size[0] / size[1])
    config = scene_file.config
    radius = float(config.of(config.settings.effect).radius)
    ray_scene = RayScene.from_scene(model)
    hits = primary_hits(ray_scene, camera, size)
    settings = ReferenceSettings(radius, spp)
    rules = {
        "extent": lambda s, p, t: np.full(len(p), 1e-5 * s.extent()),
        "ulps x 1/4": lambda s, p, t: surface_offsets(s, p, t) / 4,
        "ulps x 1": surface_offsets,
        "ulps x 4": lambda s, p, t: surface_offsets(s, p, t) * 4,
    }
    ids = np.flatnonzero(hits.mask.ravel())
    points, tris = hits.points.reshape(-1, 3)[ids], hits.triangles.ravel()[ids]
    images = {name: trace_occlusion(ray_scene, hits, settings,
                                    offsets=rule(ray_scene, points, tris))[hits.mask]
              for name, rule in rules.items()}
    base = images["ulps x 1"]
    out = []
    for name, rule in rules.items():
        diff = images[name].astype(np.float64) - base
        out.append((name, float(np.mean(rule(ray_scene, points, tris))),
                    float(images[name].mean()), float(diff.mean()),
                    float(diff.std() / np.sqrt(diff.size)), float(np.mean(diff != 0))))
    return radius, int(hits.mask.sum()), out


def main(argv: list[str] | None = None) -> int:
    """Print one Markdown table per scene."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("scenes", nargs="*", default=[str(bundled_scenes() / "default.toml"),
                                                      str(bundled_scenes() / "sponza.toml")])
    parser.add_argument("--size", default="320x240")
    parser.add_argument("--spp", type=int, default=1024)
    args = parser.parse_args(argv)
    size = parse_size(args.size)
    for path in args.scenes:
        start = time.perf_counter()
        radius, pixels, table = rows(path, size, args.spp)
        print(f"\n{os.path.basename(path)}, {size[0]}x{size[1]}, {args.spp} spp, radius "
              f"{radius:g}, {pixels} covered pixels ({time.perf_counter() - start:.0f} s)\n")
        print("| ray offset | mean offset | mean AO | minus ulps x 1 | SE | pixels changed |")
        print("|---|---|---|---|---|---|")
        for name, offset, mean, diff, se, changed in table:
            print(f"| {name} | {offset:.2e} | {mean:.6f} | {diff:+.6f} | {se:.6f} | "
                  f"{changed:.2%} |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
