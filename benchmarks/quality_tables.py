"""The tables of docs/quality.md: `kurv compare` over the shipped scenes at two radii each.

Each (scene, radius) below is one comparison of `TABLE_EFFECTS` against the cosine reference:
`kurv compare`'s default effect list (`COMPARE_EFFECTS` of tools/variants.py) with
`curvature_ao[radius]`, the radius-scale estimator that was the default before issue 19, beside
the default, so that the old default and the new stand in one table. The output is Markdown, one
table per comparison, with the command that reproduces it. References are cached, so a second run
only renders the effects.

Run: ``python -m benchmarks.quality_tables [--size 640x480] [--spp 256] [--out FILE.md]``.
"""

from __future__ import annotations

import argparse
import time

from kurv.effects import default_config, pipeline
from kurv.engine.config import parse_size
from kurv.engine.output import write_text
from kurv.engine.reference.regions import REGIONS
from kurv.engine.render.offscreen import OffscreenRenderer
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.comparison import compare
from kurv.tools.options import bundled_scenes
from kurv.tools.variants import COMPARE_EFFECTS, variants_or_defaults

# scene file -> the two radii (world units): a small one, where curvature dominates, and the
# scale of the scene's shapes. The analytic scenes' radii are those of their closed forms.
CASES = {
    "default.toml": (0.05, 0.2),  # the dragon, about 1.8 long
    "bunny.toml": (0.005, 0.02),  # about 0.15 tall
    "sponza.toml": (0.25, 1.0),  # about 36 long
    "sphere_inside.toml": (0.5, 1.0),  # unit sphere: A = (r / 2)^2
    "cylinder_inside.toml": (0.5, 1.0),  # unit cylinder
    "box_corner.toml": (0.5, 1.0),  # side 4
    "sphere_outside.toml": (0.5, 1.0),  # convex: A = 0
}

# `kurv compare`'s default list with the pre-issue-19 default after the default
TABLE_EFFECTS = (COMPARE_EFFECTS[0], "curvature_ao[radius]", *COMPARE_EFFECTS[1:])


def table(result, command: str, seconds: float) -> str:
    """One comparison as Markdown: the command, then one row per effect."""
    ref = result.reference
    counts = ", ".join(f"{name} {int((result.labels == i + 1).sum())}"
                       for i, name in enumerate(REGIONS))
    lines = [f"`{command}` (reference mean A {ref.ao[result.labels > 0].mean():.4f}; "
             f"pixels: {counts}; {seconds:.0f} s)", "",
             "| effect | MAE | RMSE | bias | SSIM | " + " | ".join(
                 f"{r} MAE | {r} bias" for r in REGIONS) + " |",
             "|---" * (5 + 2 * len(REGIONS)) + "|"]
    for name, m in result.scores.items():
        cells = [_cell(m["mae"]), _cell(m["rmse"]), _cell(m["bias"], True), _cell(m["ssim"])]
        for r in REGIONS:
            cells += [_cell(m["regions"][r]["mae"]), _cell(m["regions"][r]["bias"], True)]
        lines.append(f"| {name} | " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _cell(value, signed: bool = False) -> str:
    if value is None:
        return "-"
    return f"{value:+.4f}" if signed else f"{value:.4f}"


def main(argv: list[str] | None = None) -> int:
    """Run every comparison and print (or write) the Markdown."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--spp", type=int, default=256)
    parser.add_argument("--out", help="write the Markdown here instead of printing it")
    args = parser.parse_args(argv)
    size = parse_size(args.size)
    variants = variants_or_defaults(None, TABLE_EFFECTS)
    effects = ",".join(v.name for v in variants)  # quoted in the command: brackets glob
    parts = []
    with OffscreenRenderer(pipeline()) as offscreen:
        for name, radii in CASES.items():
            scene = SceneFile.load(bundled_scenes() / name, default_config())
            for radius in radii:
                start = time.perf_counter()
                result = compare(offscreen, scene, variants, size=size, radius=radius,
                                 spp=args.spp, progress=False)
                command = (f"kurv compare scenes/{name} --size {args.size} "
                           f"--radius {radius:g} --spp {args.spp} --effects '{effects}'")
                parts.append(table(result, command, time.perf_counter() - start))
                print(parts[-1] if not args.out else f"done: {command}", flush=True)
    if args.out:
        write_text(args.out, "\n".join(parts))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
