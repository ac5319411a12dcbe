"""How `kurv compare` splits the scored pixels into regions (engine/reference/regions.py), per
scene and image size at the scene file's radius: the table of docs/quality.md ("Which pixels are
scored, and the regions"). Only primary rays are traced (no AO), so it takes seconds.

Run: ``python -m benchmarks.region_shares [SCENE.toml ...] [--sizes 320x240,640x480,1280x960]``
(default: the dragon and Sponza, the check cases; the bunny and the armadillo were the tuning
cases).
"""

from __future__ import annotations

import argparse

import numpy as np

import kurv
from kurv.engine.reference.raytrace import RayScene, primary_hits
from kurv.engine.reference.regions import REGIONS, classify
from kurv.tools.options import bundled_scenes
from kurv.tools.reference import reference_radius


def shares(scene: str, size: tuple[int, int]) -> tuple[float, np.ndarray]:
    """(the radius, the share of the scored pixels in each region) of `scene` at `size`."""
    with kurv.open(scene, size=size) as session:
        stage = session.stage  # the camera, the model and the radius
        radius = reference_radius(stage)
        hits = primary_hits(RayScene.from_scene(stage.posed()), stage.camera, size)
        counts = np.bincount(classify(hits, stage.camera, size, radius).ravel(),
                             minlength=len(REGIONS) + 1)[1:]
    return radius, counts / max(counts.sum(), 1)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("scenes", nargs="*",
                        default=[str(bundled_scenes() / n) for n in ("default.toml",
                                                                       "sponza.toml")])
    parser.add_argument("--sizes", default="320x240,640x480,1280x960")
    args = parser.parse_args()
    sizes = [tuple(int(v) for v in s.split("x")) for s in args.sizes.split(",")]
    print("| scene (radius) | size | " + " | ".join(REGIONS) + " |")
    print("|---|---|" + "---|" * len(REGIONS))
    for scene in args.scenes:
        for w, h in sizes:
            radius, share = shares(scene, (w, h))
            cells = " | ".join(f"{s:.0%}".replace("%", " %") for s in share)
            print(f"| {scene.rsplit('/', 1)[-1]} ({radius:g}) | {w}x{h} | {cells} |")


if __name__ == "__main__":
    main()
