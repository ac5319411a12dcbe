"""Make the pictures in docs/images/ (and the README's), each from one `kurv render` command.

    python -m benchmarks.make_doc_images [NAME ...]

The list below is the only place the pictures are defined: the docs show the command of each.
"""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from kurv.tools.cli import main as kurv

REPO = Path(__file__).resolve().parent.parent
DOCS = REPO / "docs" / "images"
DRAGON = "scenes/default.toml --size 640x480"

# name -> arguments of `kurv render` (the output path is added).
IMAGES = {
    "default": "scenes/default.toml --size 960x720",
    "dragon_lambert": f"{DRAGON} --effect none",
    "dragon_ao_exact": f"{DRAGON} --view ao",
    "dragon_composite": DRAGON,
    "dragon_ao_paper": f"{DRAGON} --view ao --set curvature_ao.mode=paper",
    "dragon_ao_gbuffer": f"{DRAGON} --view ao --set curvature_ao.pipeline=gbuffer",
    "dragon_curvature": f"{DRAGON} --view curvature",
    "dragon_ssao": f"{DRAGON} --effect ssao --set ssao.blur=true",
    "dragon_ssao_ao": f"{DRAGON} --effect ssao --set ssao.blur=true --view ao",
    "dragon_ssao_raw": f"{DRAGON} --effect ssao --view ao",
    "dragon_hbao": f"{DRAGON} --effect hbao --set hbao.blur=true",
    "dragon_hbao_ao": f"{DRAGON} --effect hbao --set hbao.blur=true --view ao",
    "dragon_hbao_raw": f"{DRAGON} --effect hbao --view ao",
    "dragon_gtao": f"{DRAGON} --effect gtao --set gtao.blur=true",
    "dragon_gtao_ao": f"{DRAGON} --effect gtao --set gtao.blur=true --view ao",
    "dragon_gtao_raw": f"{DRAGON} --effect gtao --view ao",
    "dragon_gtao_bitmask_raw": f"{DRAGON} --effect gtao --set gtao.mode=bitmask --view ao",
}


def main(argv: list[str] | None = None) -> int:
    """Render the named pictures (all by default) into docs/images/."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("names", nargs="*", metavar="NAME", help=", ".join(IMAGES))
    args = parser.parse_args(argv)
    unknown = [n for n in args.names if n not in IMAGES]
    if unknown:
        parser.error(f"unknown picture '{unknown[0]}'")
    status = 0
    for name in args.names or IMAGES:
        scene, *options = shlex.split(IMAGES[name])
        status |= kurv(["render", str(REPO / scene), *options, "-o", str(DOCS / f"{name}.png")])
    return status


if __name__ == "__main__":
    raise SystemExit(main())
