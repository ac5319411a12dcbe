"""The pictures of docs/motion.md.

    python -m benchmarks.motion_images

  * motion_cesium.png: CesiumMan walking at 320x240, the lit frame and its motion vectors over
    one frame at 24 fps (hue: direction, brightness: length, 4 px at full brightness);
  * accumulation_dragon.png: the dragon's AO (visibility 1 - A) at 320x240 after 8 frames of an
    orbit 2 degrees per frame: GTAO low without accumulation, GTAO low with it, GTAO high
    without it, and the ray-traced reference (64 spp, from the cache `kurv compare --motion`
    fills);
  * motion_error_dragon.gif is written by ``kurv compare scenes/default.toml --motion orbit:24:2
    --size 320x240 --spp 64 --effects 'gtao[low]' curvature_ao --out DIR`` (docs/motion.md).
"""

from __future__ import annotations

import colorsys
from pathlib import Path

import numpy as np
from PIL import Image

from kurv.effects import default_config, pipeline
from kurv.engine.params import Override
from kurv.engine.reference.reference_ao import ReferenceSettings
from kurv.engine.reference.temporal import orbit_cameras
from kurv.engine.render.offscreen import OffscreenRenderer
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.reference import reference_radius, trace_reference

REPO = Path(__file__).resolve().parent.parent
DOCS = REPO / "docs" / "images"
SIZE = (320, 240)
GAP = 4


def motion_colours(motion: np.ndarray, full: float = 4.0) -> np.ndarray:
    """(h, w, 3) uint8: hue = direction of (dx, dy), value = length / `full` pixels."""
    dx, dy = motion[..., 0], motion[..., 1]
    hue = (np.arctan2(dy, dx) / (2 * np.pi)) % 1.0
    value = np.clip(np.hypot(dx, dy) / full, 0.0, 1.0)
    rgb = np.array([colorsys.hsv_to_rgb(h, 1.0, v) for h, v in zip(hue.ravel(), value.ravel(),
                                                                    strict=True)])
    return (rgb.reshape(*motion.shape[:2], 3) * 255).astype(np.uint8)


def grey(values: np.ndarray, covered: np.ndarray) -> np.ndarray:
    """Visibility 1 - A as an 8-bit grey image, the background mid grey (as the ao view)."""
    v = np.where(covered, np.clip(1.0 - values, 0, 1), 0.5)
    return np.repeat((v * 255).astype(np.uint8)[..., None], 3, axis=-1)


def side_by_side(images: list[np.ndarray]) -> np.ndarray:
    h = images[0].shape[0]
    gap = np.full((h, GAP, 3), 255, np.uint8)
    parts = []
    for im in images:
        parts += [im, gap]
    return np.concatenate(parts[:-1], axis=1)


def cesium(r: OffscreenRenderer) -> np.ndarray:
    scene = SceneFile.load(REPO / "scenes" / "cesium_man.toml", default_config())
    stage = r.stage(scene, size=SIZE, time=0.5 - 1 / 24)
    r.reset_history()
    r.render(stage)
    result = r.render(stage.with_pose(0, 0.5), ("motion",))
    return side_by_side([result.image, motion_colours(result.arrays["motion"])])


def accumulation(r: OffscreenRenderer) -> np.ndarray:
    scene = SceneFile.load(REPO / "scenes" / "default.toml", default_config())
    cameras = orbit_cameras(r.stage(scene, size=SIZE).camera, 9, 2.0)
    shown = []
    for preset, accumulate in (("low", False), ("low", True), ("high", False)):
        values = {"slices": {"low": 1, "high": 3}[preset], "steps": {"low": 2, "high": 3}[preset]}
        overrides = [Override("gtao", "blur", False),
                     Override("gtao", "accumulate", accumulate),
                     *(Override("gtao", k, v) for k, v in values.items())]
        stage = r.stage(scene, size=SIZE, effect="gtao", overrides=overrides, camera=cameras[0])
        r.reset_history()
        for camera in cameras:
            arrays = r.render(stage.with_camera(camera), ("ao", "depth")).arrays
        shown.append(grey(arrays["ao"], arrays["depth"] > 0))
    stage = r.stage(scene, size=SIZE, effect="gtao", camera=cameras[-1])
    settings = ReferenceSettings(reference_radius(stage), 64, "cosine")
    reference = trace_reference(stage, settings, progress=False)
    shown.append(grey(reference.ao, reference.hits.mask))
    return side_by_side(shown)


def main() -> None:
    DOCS.mkdir(parents=True, exist_ok=True)
    with OffscreenRenderer(pipeline()) as r:
        for name, make in (("motion_cesium", cesium), ("accumulation_dragon", accumulation)):
            path = DOCS / f"{name}.png"
            Image.fromarray(make(r)).save(path)
            print(f"wrote {path}")


if __name__ == "__main__":
    main()
