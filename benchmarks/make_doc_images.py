"""Make the pictures in docs/images/ (and the README's), each from one `kurv render` command.

    python -m benchmarks.make_doc_images [NAME ...]

The list below is the only place the pictures are defined: the docs show the command of each.
The close-ups (`CLOSEUPS`) put side by side, cropped from 1280x960 frames: the ray-traced
reference, HBAO 8x4, curvature AO at the pixel scale (before issue 11), at the radius scale
(before issue 19), the first area estimator (`curvature_ao[fade]`) and the default, each as
visibility 1 - A.
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

import numpy as np
from PIL import Image

from kurv.tools.cli import main as kurv

REPO = Path(__file__).resolve().parent.parent
DOCS = REPO / "docs" / "images"
DRAGON = "scenes/default.toml --size 640x480"

# name -> arguments of `kurv render` (the output path is added).
IMAGES = {
    "default": "scenes/default.toml --size 960x720",
    "dragon_lambert": f"{DRAGON} --effect none",
    "dragon_ao_exact": f"{DRAGON} --view ao --set curvature_ao.scale=pixel",
    "dragon_composite": f"{DRAGON} --set curvature_ao.scale=pixel",
    "dragon_ao_paper": f"{DRAGON} --view ao --set curvature_ao.mode=paper "
                       "--set curvature_ao.scale=pixel",
    "dragon_ao_gbuffer": f"{DRAGON} --view ao --set curvature_ao.pipeline=gbuffer",
    "dragon_curvature": f"{DRAGON} --view curvature --set curvature_ao.scale=pixel",
    "dragon_depth": f"{DRAGON} --view depth",
    "dragon_ao_multi": f"{DRAGON} --view ao",
    "dragon_ao_radius": f"{DRAGON} --view ao --set curvature_ao.scale=radius",
    "dragon_ssao": f"{DRAGON} --effect ssao",
    "dragon_ssao_ao": f"{DRAGON} --effect ssao --view ao",
    "dragon_ssao_raw": f"{DRAGON} --effect ssao --set ssao.blur=false --view ao",
    "dragon_hbao": f"{DRAGON} --effect hbao",
    "dragon_hbao_ao": f"{DRAGON} --effect hbao --view ao",
    "dragon_hbao_raw": f"{DRAGON} --effect hbao --set hbao.blur=false --view ao",
    "dragon_gtao": f"{DRAGON} --effect gtao",
    "dragon_gtao_ao": f"{DRAGON} --effect gtao --view ao",
    "dragon_gtao_raw": f"{DRAGON} --effect gtao --set gtao.blur=false --view ao",
    "dragon_gtao_bitmask_raw": f"{DRAGON} --effect gtao --set gtao.blur=false "
                               "--set gtao.mode=bitmask --view ao",
}


# name -> (scene, radius, crop box (left, top, width, height) in a 1280x960 frame).
CLOSEUPS = {
    "closeup_dragon": ("scenes/default.toml", 0.2, (380, 560, 320, 240)),
    "closeup_bunny": ("scenes/bunny.toml", 0.02, (520, 580, 320, 240)),
    # the body behind the neck, where the radius scale's silhouette echoes were plainest
    "closeup_echo": ("scenes/default.toml", 0.2, (560, 300, 320, 320)),
}
CLOSEUP_PANELS = ("reference", "hbao", "curvature_ao[scale=pixel]", "curvature_ao[scale=radius]",
                  "curvature_ao[occluder=fade,stagger=0,stagger_far=0,clamp=each,max_offset=0.25,"
                  "offscreen=skip]",
                  "curvature_ao")


def closeup(name: str) -> Path:
    """Render one close-up strip (`CLOSEUP_PANELS`, left to right) into docs/images/."""
    import tempfile

    scene, radius, (x, y, w, h) = CLOSEUPS[name]
    panels = []
    with tempfile.TemporaryDirectory() as tmp:
        for panel in CLOSEUP_PANELS:
            path = Path(tmp) / "a.npy"
            if panel == "reference":
                args = ["--effect", "none", "--aov", f"reference={path}",
                        "--reference-radius", str(radius)]
            else:
                effect, _, rest = panel.partition("[")
                args = ["--effect", effect, "--set", f"{effect}.radius={radius}",
                        "--aov", f"ao={path}"]
                args += [a for kv in rest.rstrip("]").split(",") if kv
                         for a in ("--set", f"{effect}.{kv}")]
            status = kurv(["render", str(REPO / scene), "--size", "1280x960", *args,
                           "-o", str(Path(tmp) / "frame.png")])
            if status:
                raise SystemExit(status)
            a = np.load(path)[y:y + h, x:x + w]
            panels.append((np.clip(1.0 - a, 0.0, 1.0) * 255).astype(np.uint8))
    out = DOCS / f"{name}.png"
    Image.fromarray(np.concatenate(panels, axis=1)).save(out)
    return out


def main(argv: list[str] | None = None) -> int:
    """Render the named pictures (all by default) into docs/images/."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    names = [*IMAGES, *CLOSEUPS]
    parser.add_argument("names", nargs="*", metavar="NAME", help=", ".join(names))
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in names]
    if unknown:
        parser.error(f"unknown picture '{unknown[0]}'")
    status = 0
    for name in args.names or names:
        if name in CLOSEUPS:
            print(f"wrote {closeup(name)}")
            continue
        scene, *options = shlex.split(IMAGES[name])
        status |= kurv(["render", str(REPO / scene), *options, "-o", str(DOCS / f"{name}.png")])
    return status


if __name__ == "__main__":
    raise SystemExit(main())
