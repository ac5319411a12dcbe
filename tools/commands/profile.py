"""`kurv profile`: per-pass GPU timings of AO effects on one scene, headless.

Every effect variant, and the frame without AO (``none``, the reference, always run), is first
rendered `--warmup` frames alone (shader compilation, texture allocation, the JIT of a CPU
rasteriser); then `--frames` rounds are timed, each rendering one frame of every variant in turn
with a fixed camera and no vsync, each pass timed by the profiler (engine/profiling/profiler.py).
Every frame's results are read before the next frame starts, so the frames do not overlap: on a CPU
rasteriser the Python work of one frame never competes with the rasterisation of another. Taking
turns puts each variant's frames next to the reference's in time, so that their paired differences
cancel the load changes of a shared machine. The report (tools/profile_report.py) gives per-pass
medians, the AO passes (the passes the effect adds to the frame), the AO cost (the frame against the
reference's, over the passes that differ: this also counts work an effect moves into the G-buffer),
the frame total, ratios to the baseline (SSAO) and the texture memory of the live graph.

The default run is the paper's setup: the dragon at 1280x960, curvature AO (exact and paper
modes; the fused default, the paper's two passes and the G-buffer pipeline) against SSAO-16,
HBAO (8x4 and 4x4) and GTAO (its default preset, XeGTAO's high), blur off.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from kurv.engine.errors import KurvError, named_as
from kurv.tools.options import (
    add_ao_resolution_option,
    add_camera_options,
    add_radius_option,
    add_set_option,
    add_size_option,
    parse_frame_options,
    scene_argument,
)
from kurv.tools.profile_report import write_outputs
from kurv.tools.profile_run import (
    DEFAULT_FRAMES,
    DEFAULT_WARMUP,
    TIMER_MODES,
    check_frame_counts,
    with_reference,
)
from kurv.tools.progress import shows_progress
from kurv.tools.variants import PROFILE_EFFECTS, variants_or_defaults

OUTPUTS = {"json": ".json", "csv": ".csv", "plot": ".png", "trace": ".json"}


def add_arguments(p: argparse.ArgumentParser) -> None:
    """The options of `kurv profile`."""
    p.description = (
        "Render a scene headless with each AO effect, taking turns frame by frame "
        "with the frame without AO, and report per-pass GPU times (median, p95, mean), each "
        "effect's AO passes, its AO cost (the difference to the frame without AO over the "
        "passes it adds or changes, paired frame by frame), the frame total, the ratio of each "
        "AO cost to the baseline's and the texture memory of the frame. With no arguments: the "
        "paper's setup (dragon, 1280x960, curvature AO exact and paper, in each pipeline, "
        "against SSAO-16, HBAO 8x4 and 4x4 and GTAO, blur off)."
    )
    p.add_argument("scene", nargs="?", metavar="SCENE.toml",
                   help="scene or model file (default: the bundled dragon scene)")
    p.add_argument("--effects", metavar="LIST",
                   help="comma-separated AO effects or variants, e.g. "
                   "'curvature_ao[mode=paper],ssao,hbao[directions=4,steps=4]'; 'none', the "
                   "frame without AO, is always timed too, as the reference of the AO costs "
                   f"(default: {','.join(PROFILE_EFFECTS)}, then every other AO effect at its "
                   "defaults)")
    add_size_option(p)
    add_radius_option(p)
    add_ao_resolution_option(p)
    p.add_argument("--frames", type=int, default=DEFAULT_FRAMES, metavar="N",
                   help="frames timed per effect, in rounds of one frame per effect (default "
                   f"{DEFAULT_FRAMES}: about a minute for the default run on a 2-core machine; "
                   "more for tighter intervals)")
    p.add_argument("--warmup", type=int, default=DEFAULT_WARMUP, metavar="N",
                   help=f"frames rendered and discarded first, per effect (default "
                   f"{DEFAULT_WARMUP})")
    p.add_argument("--timer", choices=TIMER_MODES, default="auto",
                   help="GPU timer: GL_TIME_ELAPSED queries, GL_TIMESTAMP counters with a "
                   "flush per pass, finish-fenced wall clock, or auto: calibrate and choose "
                   "(default)")
    add_set_option(p)
    add_camera_options(p)
    p.add_argument("--baseline", default="ssao", metavar="NAME",
                   help="the variant AO costs are divided by (default: ssao, if profiled)")
    p.add_argument("--json", metavar="PATH", help="write the results as JSON")
    p.add_argument("--csv", metavar="PATH",
                   help="write every sample as CSV (effect, frame, pass, gpu_ms, cpu_ms)")
    p.add_argument("--plot", metavar="PATH.png", help="write a stacked bar chart of the passes")
    p.add_argument("--trace", metavar="PATH.json",
                   help="write a Chrome trace (chrome://tracing, Perfetto): one event per pass "
                   "per frame")


def _check_outputs(args: argparse.Namespace) -> None:
    for option, suffix in OUTPUTS.items():
        path = getattr(args, option)
        if path is not None and Path(path).suffix.lower() != suffix:
            raise KurvError(f"'{path}' must end with {suffix}", f"--{option}")


def run(args: argparse.Namespace) -> int:
    """Profile every variant, print the tables and write the requested files."""
    check_frame_counts(args.frames, args.warmup, ("--frames", "--warmup"))
    scene = scene_argument(args.scene)
    _check_outputs(args)
    variants = variants_or_defaults(args.effects, PROFILE_EFFECTS)
    if args.effects is not None and args.baseline != "ssao" and not any(
            v.name == args.baseline for v in with_reference(variants)):
        raise KurvError(f"'{args.baseline}' is not among the profiled effects", "--baseline")
    options = parse_frame_options(args)  # --size, --radius, --set and the camera

    from kurv.tools.api import Session  # GL once the arguments are fine

    with Session() as session, named_as({"size": "--size"}):
        session.set(**options.session_args())
        session.open(scene)
        result = session.profile_run(variants, frames=args.frames, warmup=args.warmup,
                                     timer=args.timer, baseline=args.baseline,
                                     progress=shows_progress())
    write_outputs(result, args)
    return 0


