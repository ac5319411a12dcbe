"""`kurv compare`: score AO effects against the ray-traced reference AO.

Renders each effect (or variant, see tools/variants.py) with its `radius` parameter set to the same
world-space radius, traces the reference at that radius (tools/reference.py; cached), and reports
per effect MAE, RMSE, bias and SSIM over the scored pixels, and MAE, RMSE and bias per region
(engine/reference/metrics.py, engine/reference/regions.py; docs/quality.md explains the method). The
buffer scored is ``ao``, the effect's final output; every effect's blur is off unless ``--set`` or
the variant turns it on (``ssao[blur=true]``).
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from pathlib import Path

from kurv.engine.errors import KurvError, named_as, say
from kurv.engine.reference import DEFAULT_SPP, MAX_TEMPORAL_VIEWS, WEIGHTINGS
from kurv.tools.options import (
    add_camera_options,
    add_set_option,
    add_size_option,
    parse_frame_options,
)
from kurv.tools.variants import COMPARE_EFFECTS, variants_or_defaults

# The API's names of what the command line's options give (errors name the option).
OPTION_NAMES = {"spp": "--spp", "orbit": "--temporal", "radius": "--radius",
                "weighting": "--weighting", "size": "--size"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of `kurv compare`."""
    p.description = (
        "Render AO effects at one world-space radius and score them against the "
        "ray-traced reference AO (cosine-weighted rays of length R from each visible point "
        "around its geometric normal), over all scored pixels and per region (smooth, crease, "
        "contact). The reference is cached on disk; see docs/quality.md."
    )
    p.add_argument("scene", nargs="?", metavar="SCENE",
                   help="scene file or model file (default: the bundled dragon scene)")
    p.add_argument("--effects", nargs="+", metavar="EFFECT",
                   help="effects or variants, separated by spaces or commas, e.g. ssao "
                   "'hbao[directions=4,steps=4]' 'curvature_ao[mode=paper]'; 'none' scores "
                   f"no AO at all (default: {','.join(COMPARE_EFFECTS)}, then every other AO "
                   "effect at its defaults)")
    p.add_argument("--radius", type=float, metavar="R",
                   help="AO radius in world units, set as every effect's radius and the rays' "
                   "length (default: the radius the scene's AO effect runs with: its own, else "
                   "the frame's radius, whose auto is a fraction of the model's bounding radius)")
    add_size_option(p)
    p.add_argument("--spp", type=int, default=DEFAULT_SPP, metavar="N",
                   help=f"reference rays per pixel (default {DEFAULT_SPP})")
    p.add_argument("--weighting", choices=WEIGHTINGS, default="cosine",
                   help="reference ray distribution: cosine (the ground truth, default) or "
                   "uniform (solid angle)")
    add_set_option(p)
    add_camera_options(p)
    p.add_argument("--temporal", type=int, default=0, metavar="N",
                   help="also render and trace N views 1 degree apart around the scene's "
                   "target and report each effect's temporal error (N >= 2; each view traces "
                   f"its own reference; at most {MAX_TEMPORAL_VIEWS})")
    p.add_argument("--json", metavar="PATH", help="write the scores as JSON")
    p.add_argument("--out", metavar="DIR",
                   help="write a picture grid (compare.png) and the arrays (.npy) into DIR")
    p.add_argument("--workers", type=int, metavar="N",
                   help="threads tracing the reference (default: one per core)")
    p.add_argument("--no-cache", action="store_true",
                   help="trace the reference again instead of reading the cache")


def run(args: argparse.Namespace) -> int:
    """Compare, print the table, write what was asked for."""
    options = parse_frame_options(args)
    if args.radius is not None and not (math.isfinite(args.radius) and args.radius > 0):
        raise KurvError(f"{args.radius:g} is not a radius: give a positive number of world "
                        "units", "--radius")
    if args.json and (Path(args.json).suffix.lower() != ".json" or args.json.endswith("/")):
        raise KurvError(f"'{args.json}' must end with .json", "--json")
    from kurv.engine.reference.reference_ao import ReferenceSettings

    with named_as(OPTION_NAMES):  # what needs no scene, checked before GL starts
        ReferenceSettings(1.0, args.spp, args.weighting).check()
        if args.temporal and not 2 <= args.temporal <= MAX_TEMPORAL_VIEWS:
            raise KurvError(f"{args.temporal} is out of range (2 to {MAX_TEMPORAL_VIEWS} views, "
                            "MAX_TEMPORAL_VIEWS)", "orbit")
    variants = variants_or_defaults(",".join(args.effects) if args.effects else None,
                                    COMPARE_EFFECTS)
    from rich.console import Console

    from kurv.engine.output import OutputBatch, write_text
    from kurv.tools.api import Session
    from kurv.tools.comparison import score_tables

    with Session() as session, named_as(OPTION_NAMES):
        session.set(**options.session_args())
        session.open(Path(args.scene) if args.scene else None)
        result = session.compare_variants(
            variants, radius=args.radius, spp=args.spp, weighting=args.weighting,
            workers=args.workers, cache=not args.no_cache, progress=sys.stderr.isatty(),
            orbit=args.temporal)
    console = Console(width=None if sys.stdout.isatty() else 120)  # files get whole tables
    for table in score_tables(result):
        console.print(table)
    written: list[str | Path] = []
    with OutputBatch() as batch:  # every output in place, or none (an error, Ctrl-C)
        if args.json:
            write_text(args.json, json.dumps(result.to_json(), indent=2) + "\n", batch=batch)
            written.append(args.json)
        if args.out:
            from kurv.tools.compare_figure import write_outputs  # matplotlib only when asked

            written += write_outputs(result, Path(args.out), batch=batch)
    for path in written:
        say(f"wrote {path}")
    return 0


