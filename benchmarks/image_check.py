"""Before/after image check: render a fixed set of frames, save them, and diff two saved sets.

A change to the frame's formats or passes (the G-buffer's targets, the composite, the AO
resolution) is checked by rendering the same cases on the commit before and after it:

    python -m benchmarks.image_check save DIR [--size 320x240]      # on each commit
    python -m benchmarks.image_check diff BEFORE AFTER              # the table

Each case is a scene file x an AO effect variant (`Variant` syntax, e.g. ``gtao[normals=depth]``)
rendered with the lit view, and its ``ao``, ``depth``, ``normal`` and ``albedo`` buffers. The
diff gives, per case and buffer, the largest absolute difference, the share of pixels that
differ at all and, for the 8-bit image, the share that differ by more than one step. The
script uses only the public rendering API, so it runs on older commits too (run it with that
commit's interpreter: ``cd OLD && .venv/bin/python /path/to/benchmarks/image_check.py save``).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

SCENES = ("default.toml", "box_corner.toml", "sphere_inside.toml", "plane.toml",
          "damaged_helmet.toml", "cesium_milk_truck.toml", "sponza.toml")
EFFECTS = ("none", "curvature_ao", "curvature_ao[paper]", "curvature_ao[pipeline=two_pass]",
           "curvature_ao[pipeline=gbuffer]", "curvature_ao[blur=true]", "ssao",
           "ssao[blur=false]", "hbao", "gtao", "gtao[normals=depth]")
BUFFERS = ("ao", "depth", "normal", "albedo")


def save(out: Path, size: tuple[int, int], scenes: list[str], effects: list[str]) -> None:
    from kurv.effects import pipeline, registry
    from kurv.engine.render.offscreen import OffscreenRenderer
    from kurv.engine.scene.scene_file import SceneFile
    from kurv.tools.options import bundled_scenes
    from kurv.tools.variants import parse_variants

    out.mkdir(parents=True, exist_ok=True)
    pipe = pipeline()
    variants = parse_variants(",".join(effects), registry())
    with OffscreenRenderer(pipe) as r:
        for scene_name in scenes:
            scene = SceneFile.load(bundled_scenes() / scene_name, _defaults(pipe))
            for v in variants:
                result = _render(r, scene, BUFFERS, overrides=v.overrides, size=size,
                                 effect=v.effect, view="composite")
                arrays = {f"buffer_{k}": a for k, a in result.arrays.items()}
                np.savez_compressed(out / f"{Path(scene_name).stem}__{v.name}.npz",
                                    image=result.image, **arrays)
                print(f"saved {scene_name} {v.name}", flush=True)


def diff(before: Path, after: Path) -> None:
    rows = []
    for path in sorted(before.glob("*.npz")):
        other = after / path.name
        if not other.exists():
            print(f"{path.stem}: missing in {after}")
            continue
        a, b = np.load(path), np.load(other)
        image = np.abs(a["image"].astype(int) - b["image"].astype(int))
        cells = [f"image max {image.max()} px>0 {np.mean(image.max(-1) > 0):.2%} "
                 f">1 {np.mean(image.max(-1) > 1):.3%}"]
        for name in BUFFERS:
            key = f"buffer_{name}"
            if key in a and key in b:
                d = np.abs(a[key] - b[key])
                cells.append(f"{name} {d.max():.2g}/{np.mean(d > 0):.1%}")
        rows.append(f"{path.stem:55s} " + "  ".join(cells))
    print("\n".join(rows))


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="command", required=True)
    s = sub.add_parser("save")
    s.add_argument("dir", type=Path)
    s.add_argument("--size", default="320x240")
    s.add_argument("--scenes", default=",".join(SCENES))
    s.add_argument("--effects", default=";".join(EFFECTS), help="';'-separated variants")
    d = sub.add_parser("diff")
    d.add_argument("before", type=Path)
    d.add_argument("after", type=Path)
    args = ap.parse_args(argv)
    if args.command == "save":
        w, h = (int(v) for v in args.size.split("x"))
        save(args.dir, (w, h), args.scenes.split(","), args.effects.split(";"))
    else:
        diff(args.before, args.after)
    return 0


def _render(r, scene, exports, **settings):
    """One frame of `scene` with `settings`: a stage (since issue 20's stateless renderer), or
    configure() then render() (before)."""
    if hasattr(r, "stage"):
        return r.render(r.stage(scene, **settings), exports)
    r.configure(scene, **settings)
    return r.render(exports=exports)


def _defaults(pipe):
    """What SceneFile.load takes on this commit: the pipeline's default configuration (since
    issue 20), or the pipeline itself (before)."""
    try:
        from kurv.effects import default_config
    except ImportError:
        return pipe
    return default_config()


if __name__ == "__main__":
    sys.exit(main())
