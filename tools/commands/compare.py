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
    scene_argument,
)
from kurv.tools.variants import COMPARE_EFFECTS, variants_or_defaults

MOTION_SPP = 64  # a reference per frame: fewer rays than a still's by default
MOTION_SIZE = (320, 240)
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
    p.add_argument("scenes", nargs="*", metavar="SCENE",
                   help="scene files or model files (default: the bundled dragon scene); "
                   "several, or several radii, are scored as one case each, in parallel")
    p.add_argument("--effects", nargs="+", metavar="EFFECT",
                   help="effects or variants, separated by spaces or commas, e.g. ssao "
                   "'hbao[directions=4,steps=4]' 'curvature_ao[mode=paper]'; 'none' scores "
                   f"no AO at all (default: {','.join(COMPARE_EFFECTS)}, then every other AO "
                   "effect at its defaults)")
    p.add_argument("--radius", type=float, nargs="+", dest="radii", metavar="R",
                   help="AO radius in world units, set as every effect's radius and the rays' "
                   "length (default: the radius the scene's AO effect runs with: its own, else "
                   "the frame's radius, whose auto is a fraction of the model's bounding "
                   "radius); several radii are one case each")
    add_size_option(p)
    p.add_argument("--spp", type=int, metavar="N",
                   help=f"reference rays per pixel (default {DEFAULT_SPP}; with --motion "
                   f"{MOTION_SPP})")
    p.add_argument("--weighting", choices=WEIGHTINGS, default="cosine",
                   help="reference ray distribution: cosine (the ground truth, default) or "
                   "uniform (solid angle)")
    add_set_option(p)
    add_camera_options(p)
    p.add_argument("--temporal", type=int, default=0, metavar="N",
                   help="also render and trace N views 1 degree apart around the scene's "
                   "target and report each effect's temporal error (N >= 2; each view traces "
                   f"its own reference; at most {MAX_TEMPORAL_VIEWS})")
    p.add_argument("--motion", metavar="SEQUENCE",
                   help="score AO in motion instead of a still: orbit:FRAMES[:DEGREES] (the "
                   "camera turning DEGREES per frame, default 2) or clip:FRAMES[:FPS] (an "
                   "animated model's clip, default 24 fps), frame by frame against each frame's "
                   "reference: MAE over time, flicker, ghosting after disocclusions and the lag "
                   "after the cut, each effect without and with temporal accumulation; default "
                   f"size {MOTION_SIZE[0]}x{MOTION_SIZE[1]} (docs/motion.md)")
    p.add_argument("--json", metavar="PATH", help="write the scores as JSON")
    p.add_argument("--out", metavar="DIR",
                   help="write a picture grid (compare.png) and the arrays (.npy) into DIR")
    p.add_argument("--workers", type=int, metavar="N",
                   help="threads tracing the reference (default: one per core)")
    p.add_argument("--no-cache", action="store_true",
                   help="trace the reference again instead of reading the cache")
    p.add_argument("--jobs", type=int, metavar="N",
                   help="local processes scoring the cases of several scenes or radii "
                   "(default: one per core; 1: one after the other)")
    p.add_argument("--scheduler", metavar="ADDRESS",
                   help="score the cases as tasks on the Dask cluster of this scheduler "
                   "(e.g. tcp://10.0.0.5:8786); each task's reference is cached here")


def run(args: argparse.Namespace) -> int:
    """Compare, print the table, write what was asked for."""
    for text in args.scenes or []:  # every scene's path, before the heavy imports
        scene_argument(text)
    radii = args.radii or [None]
    for radius in radii:
        if radius is not None and not (math.isfinite(radius) and radius > 0):
            raise KurvError(f"{radius:g} is not a radius: give a positive number of world "
                            "units", "--radius")
    args.radius = radii[0] if len(radii) == 1 else None  # the frame's, for one case
    options = parse_frame_options(args)
    if args.json and (Path(args.json).suffix.lower() != ".json" or args.json.endswith("/")):
        raise KurvError(f"'{args.json}' must end with .json", "--json")
    if args.jobs is not None and args.jobs < 1:
        raise KurvError(f"{args.jobs} is not a number of processes (1 or more)", "--jobs")
    from kurv.engine.reference.reference_ao import ReferenceSettings

    with named_as(OPTION_NAMES):  # what needs no scene, checked before GL starts
        ReferenceSettings(1.0, DEFAULT_SPP if args.spp is None else args.spp,
                          args.weighting).check()
        if args.temporal and not 2 <= args.temporal <= MAX_TEMPORAL_VIEWS:
            raise KurvError(f"{args.temporal} is out of range (2 to {MAX_TEMPORAL_VIEWS} views, "
                            "MAX_TEMPORAL_VIEWS)", "orbit")
    variants = variants_or_defaults(",".join(args.effects) if args.effects else None,
                                    COMPARE_EFFECTS)
    spp = DEFAULT_SPP if args.spp is None else args.spp
    several = len(args.scenes) > 1 or len(radii) > 1 or args.scheduler
    if args.motion is not None and several:
        raise KurvError("takes one scene and one radius (not several cases)", "--motion")
    if several:
        return _run_cases(args, options, [v.name for v in variants], radii, spp)
    args.scene = args.scenes[0] if args.scenes else None
    if args.motion is not None:
        return _run_motion(args, options, variants)
    from rich.console import Console

    from kurv.engine.output import OutputBatch, write_text
    from kurv.tools.api import Session
    from kurv.tools.comparison import score_tables

    with Session() as session, named_as(OPTION_NAMES):
        session.set(**options.session_args())
        session.open(Path(args.scene) if args.scene else None)
        result = session.compare_variants(
            variants, radius=radii[0], spp=spp, weighting=args.weighting,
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



def _run_cases(args: argparse.Namespace, options, effects: list[str],
               radii: list[float | None], spp: int) -> int:
    """Several scenes or radii: one case each (tools/cases.py), in local processes or on a
    Dask cluster; one summary table, and ``--json`` as ``{"cases": [...]}``."""
    from rich.console import Console
    from rich.table import Table

    from kurv.engine.output import write_text
    from kurv.engine.reference.reference_ao import ReferenceSettings
    from kurv.tools.cases import Case, run_cases
    from kurv.tools.printing import markup

    for option, value in (("--out", args.out), ("--temporal", args.temporal)):
        if value:
            raise KurvError("takes one scene and one radius (not several cases)", option)
    for scene in args.scenes:
        if not Path(scene).is_file():
            raise KurvError("no such scene or model file", scene)
    for radius in radii:  # every case's settings checked before any task starts
        ReferenceSettings(radius or 1.0, spp, args.weighting).check()
    camera = tuple((k, tuple(v) if isinstance(v, list) else v)
                   for k, v in options.camera.items())
    cases = [Case(scene, tuple(effects), radius, options.settings.get("size"), spp,
                  args.weighting, tuple(args.overrides), camera, args.workers,
                  not args.no_cache)
             for scene in (args.scenes or [None]) for radius in radii]

    def progress(index: int, result) -> None:
        if sys.stderr.isatty():
            say(f"kurv: scored {result.case.label}", stderr=True)

    results = run_cases(cases, jobs=args.jobs, scheduler=args.scheduler,
                        cache=not args.no_cache, on_result=progress)
    table = Table(title=f"AO error against the reference, {len(cases)} cases "
                  f"({spp} spp, {args.weighting})")
    for column in ("scene", "radius", "effect", "MAE", "RMSE", "bias", "SSIM"):
        table.add_column(column, justify="left" if column in ("scene", "effect") else "right")
    for result in results:
        doc = result.scores
        for effect, m in doc["effects"].items():
            table.add_row(markup(doc["scene"]), f"{doc['radius']:g}", markup(effect),
                          *(_cell(m[k], k == "bias") for k in ("mae", "rmse", "bias", "ssim")))
    Console(width=None if sys.stdout.isatty() else 120).print(table)
    if args.json:
        write_text(args.json, json.dumps({"cases": [r.scores for r in results]}, indent=2)
                   + "\n")
        say(f"wrote {args.json}")
    return 0


def _cell(value: float | None, signed: bool = False) -> str:
    if value is None:
        return "-"
    return f"{value:+.4f}" if signed else f"{value:.4f}"


def _run_motion(args: argparse.Namespace, options, variants) -> int:
    """`kurv compare --motion`: the sequence's table, JSON and error GIF."""
    from kurv.engine.output import write_text
    from kurv.tools.api import Session
    from kurv.tools.motion_compare import MotionSequence, report, write_error_gif

    sequence = MotionSequence.parse(args.motion)
    if args.temporal:
        raise KurvError("--temporal cannot be combined with --motion (which measures the "
                        "flicker itself)", "--motion")
    settings = options.session_args()
    if "size" not in options.settings:
        settings["size"] = MOTION_SIZE
    with Session() as session, named_as(OPTION_NAMES):
        session.set(**settings)
        session.open(Path(args.scene) if args.scene else None)
        result = session.compare_motion(
            variants, sequence, radius=args.radius,
            spp=MOTION_SPP if args.spp is None else args.spp, weighting=args.weighting,
            workers=args.workers, cache=not args.no_cache, progress=sys.stderr.isatty())
    report(result)
    if args.json:
        write_text(args.json, json.dumps(result.to_json(), indent=2) + "\n")
        say(f"wrote {args.json}")
    if args.out:
        say(f"wrote {write_error_gif(result, Path(args.out) / 'motion_error.gif')}")
    return 0
