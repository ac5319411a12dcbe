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
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from kurv.effects import NO_AO as NO_EFFECT
from kurv.engine.errors import KurvError, named_as, say
from kurv.engine.params import Override, to_dict
from kurv.engine.profiling.cpu_load import CpuShare, cpu_share, cpu_times
from kurv.engine.profiling.profiler import MODES
from kurv.tools.options import (
    add_camera_options,
    add_radius_option,
    add_set_option,
    add_size_option,
    parse_frame_options,
)
from kurv.tools.profile_report import EffectRun, ProfileRun, load_average, write_outputs
from kurv.tools.variants import PROFILE_EFFECTS, Variant, blur_default, variants_or_defaults

TIMER_MODES = tuple(m for m in MODES if m != "off")
OUTPUTS = {"json": ".json", "csv": ".csv", "plot": ".png", "trace": ".json"}
MAX_PROFILE_FRAMES = 10_000  # timed frames per effect (the samples are kept, per pass)
MAX_PROFILE_WARMUP = 1_000  # untimed frames per effect


def check_frame_counts(frames: object, warmup: object,
                       sources: tuple[str, str] = ("frames", "warmup")) -> None:
    """Raise KurvError (naming `sources`) unless 1 <= frames <= `MAX_PROFILE_FRAMES` and
    0 <= warmup <= `MAX_PROFILE_WARMUP`, both integers."""
    for value, low, high, name, source in ((frames, 1, MAX_PROFILE_FRAMES, "MAX_PROFILE_FRAMES",
                                            sources[0]),
                                           (warmup, 0, MAX_PROFILE_WARMUP, "MAX_PROFILE_WARMUP",
                                            sources[1])):
        if isinstance(value, bool) or not isinstance(value, int) or not low <= value <= high:
            raise KurvError(f"{value!r} is out of range ({low} to {high} frames, {name})", source)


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
                   f"(default: {','.join(PROFILE_EFFECTS)})")
    add_size_option(p)
    add_radius_option(p)
    p.add_argument("--frames", type=int, default=100, metavar="N",
                   help="frames timed per effect, in rounds of one frame per effect (default 100)")
    p.add_argument("--warmup", type=int, default=10, metavar="N",
                   help="frames rendered and discarded first, per effect (default 10)")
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


def _variants(text: str | None) -> list[Variant]:
    """The --effects list; by default the paper's comparison, less what this build lacks."""
    variants, skipped = variants_or_defaults(text, PROFILE_EFFECTS)
    if skipped:
        say(f"kurv profile: not in this build, skipped: {', '.join(skipped)}", stderr=True)
    return variants


def overrides_for(variant: Variant, overrides: list[Override]) -> list[Override]:
    """What a variant runs with: blur off (the paper's setup) unless --set or the variant says
    otherwise, then the --set values, then the variant's own (the most specific wins)."""
    return [*blur_default(variant, overrides), *overrides, *variant.overrides]


def run(args: argparse.Namespace) -> int:
    """Profile every variant, print the tables and write the requested files."""
    check_frame_counts(args.frames, args.warmup, ("--frames", "--warmup"))
    _check_outputs(args)
    variants = _variants(args.effects)
    if args.effects is not None and args.baseline != "ssao" and not any(
            v.name == args.baseline for v in _with_reference(variants)):
        raise KurvError(f"'{args.baseline}' is not among the profiled effects", "--baseline")
    options = parse_frame_options(args)  # --size, --radius, --set and the camera

    from kurv.tools.api import Session  # GL once the arguments are fine

    with Session() as session, named_as({"size": "--size"}):
        session.set(**options.session_args())
        session.open(Path(args.scene) if args.scene else None)
        result = session.profile_run(variants, frames=args.frames, warmup=args.warmup,
                                     timer=args.timer, baseline=args.baseline)
    write_outputs(result, args)
    return 0


def profile_scene(offscreen: Any, scene: Any, variants: list[Variant], *,
                  overrides: Sequence[Override] = (), frames: int = 100, warmup: int = 10,
                  timer: str = "auto", baseline: str = "ssao") -> ProfileRun:
    """Profile `variants` (the frame without AO is added first) on `scene` (a SceneFile, its
    configuration and camera as they are) with an `OffscreenRenderer`: what `kurv profile` and
    the Python API run. The renderer's profiler is put back afterwards."""
    from kurv.effects.frame import ao_radius
    from kurv.engine.profiling.profiler import create_profiler
    from kurv.engine.render.context import gl_info
    from kurv.engine.render.resources import release_framebuffer

    variants = _with_reference(variants)
    overrides = list(overrides)
    load_before = load_average()
    previous = offscreen.renderer.profiler
    profiler = create_profiler(offscreen.ctx, timer, keep_frames=None)
    offscreen.renderer.profiler = profiler
    try:
        base = offscreen.configure(scene, effect=NO_EFFECT, view="composite",
                                   overrides=overrides)
        camera = offscreen.camera
        size = offscreen.size
        configs = {v.name: offscreen.configure(
            scene, config=base, effect=v.effect,
            overrides=overrides_for(v, overrides), camera=camera) for v in variants}
        target = offscreen.ctx.texture(size, 4)
        fbo = offscreen.ctx.framebuffer(color_attachments=[target])
        try:
            runs, cpu = _measure(offscreen.renderer, variants, configs, fbo, size, camera,
                                 profiler, frames, warmup)
            info = gl_info(offscreen.ctx)
        finally:  # fbo is the bound framebuffer: fbo.release() alone made the next one
            # created re-bind a deleted name (glPushDebugGroup then failed with 0x502)
            release_framebuffer(offscreen.ctx, fbo)
            target.release()
    finally:
        profiler.close()
        offscreen.renderer.profiler = previous
    for run in runs:  # the radius each effect ran with, in world units (its own or the frame's)
        run.params["radius"] = ao_radius(configs[run.name], offscreen.model.rest_radius, run.effect)
    return ProfileRun(
        scene=str(scene.source), size=size, frames=frames, warmup=warmup,
        timer=profiler.mode, timer_detail=profiler.describe(),
        calibration=profiler.calibration.as_dict() if profiler.calibration else None,
        device=info["renderer"], vendor=info["vendor"], gl_version=info["version"],
        camera=to_dict(camera), load=(load_before, load_average()),
        baseline=baseline, runs=runs, reference=NO_EFFECT, cpu=cpu)


def _with_reference(variants: list[Variant]) -> list[Variant]:
    """The variants plus the frame without AO (first, unless listed): every AO cost is a
    difference against it."""
    if any(v.name == NO_EFFECT for v in variants):
        return variants
    return [Variant(NO_EFFECT, NO_EFFECT), *variants]


def _measure(renderer, variants: list[Variant], configs: dict[str, Any], fbo, size, camera,
             profiler, frames: int, warmup: int) -> tuple[list[EffectRun], CpuShare | None]:
    """Warm each variant up alone, then time them in turn, one frame each per round.

    Interleaving puts every variant's i-th frame next to the reference's i-th frame in time, so
    the paired differences cancel the load changes of a shared machine (docs/performance.md).
    Returns the runs and the CPU shares of this process and of the others during the timed
    rounds (engine/profiling/cpu_load.py; None where /proc cannot be read).
    """
    graphs, pool_bytes = {}, {}
    for variant in variants:
        renderer.pool.clear()  # so that the pool's bytes are this variant's alone
        for i in range(max(warmup, 1)):  # at least one untimed frame: its graph and pool
            renderer.render(fbo, size, camera, configs[variant.name])
            profiler.resolve()
            if i == 0:
                pool_bytes[variant.name] = renderer.pool.allocated_bytes
        graphs[variant.name] = renderer.last_graph.compile()
    # Keep every variant's textures while they take turns (none is freed between its frames),
    # and allocate them all in one untimed round.
    renderer.pool.max_idle_frames = max(renderer.pool.max_idle_frames, len(variants) + 1)
    for variant in variants:
        renderer.render(fbo, size, camera, configs[variant.name])
        profiler.resolve()
    profiler.clear()
    samples: dict[str, list] = {v.name: [] for v in variants}
    walls: dict[str, list[float]] = {v.name: [] for v in variants}
    before = cpu_times()
    for _ in range(frames):
        for variant in variants:
            t0 = time.perf_counter()
            renderer.render(fbo, size, camera, configs[variant.name])
            profiler.resolve()  # wait for this frame's results: frames never overlap
            walls[variant.name].append((time.perf_counter() - t0) * 1e3)
            samples[variant.name].append(profiler.samples[-1])
    share = cpu_share(before, cpu_times())
    return [_effect_run(v, configs[v.name], graphs[v.name], renderer, size, samples[v.name],
                        walls[v.name], pool_bytes[v.name]) for v in variants], share


def _effect_run(variant: Variant, config: Any, compiled: Any, renderer: Any, size, samples,
                walls, pool_bytes: int) -> EffectRun:
    """What a variant's declarations say it costs: its own passes (with the blur and the
    curvature pass added on its behalf), the passes it changes (the G-buffer, when it asks for
    extra targets) and the passes that consume its output (the composite)."""
    effect = renderer.effects[variant.effect]
    params = config.of(variant.effect)
    ao_passes = tuple(p.name for p in compiled.live if p.owner == variant.effect)
    ao_resources = {r for p in compiled.live if p.name in ao_passes for r in p.writes}
    extras = {extra.name for extra in effect.gbuffer_extras(params)}
    changed = tuple(p.name for p in compiled.live
                    if p.name not in ao_passes and extras & set(p.writes))
    ao_resources |= extras
    consumers = tuple(p.name for p in compiled.live if p.name not in ao_passes
                      and p.name not in changed and ao_resources & set(p.reads.values()))
    textures = {res: (desc.describe(size), desc.nbytes(desc.resolve(size)))
                for res, desc in compiled.descs.items()}
    return EffectRun(
        name=variant.name, effect=variant.effect, params=to_dict(params), samples=samples,
        wall_ms=walls, ao_passes=ao_passes, textures=textures,
        ao_textures=tuple(sorted(ao_resources & set(textures))), pool_bytes=pool_bytes,
        changed_passes=changed, consumer_passes=consumers)
