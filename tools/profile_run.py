"""Profiling AO effects on one scene: what `kurv profile` and the Python API's `Session.profile`
run (tools/commands/profile.py is the command's options and output).

Every effect variant, and the frame without AO (``none``, the reference, always run), is first
rendered `warmup` frames alone (shader compilation, texture allocation, the JIT of a CPU
rasteriser); then `frames` rounds are timed, each rendering one frame of every variant in turn
with a fixed camera and no vsync, each pass timed by the profiler (engine/profiling/profiler.py).
"""

from __future__ import annotations

import time
from collections.abc import Sequence
from typing import Any

from kurv.effects import NO_AO as NO_EFFECT
from kurv.engine.errors import KurvError
from kurv.engine.params import Override, inapplicable, to_dict
from kurv.engine.profiling.cpu_load import CpuShare, cpu_share, cpu_times
from kurv.engine.profiling.profiler import MODES
from kurv.engine.render.history import previous
from kurv.tools.profile_report import EffectRun, ProfileRun, load_average
from kurv.tools.progress import Advance, progress_bar
from kurv.tools.variants import Variant, blur_default

TIMER_MODES = tuple(m for m in MODES if m != "off")
# The default run (the paper's ten variants, 1280x960) in about a minute on the 2-core llvmpipe
# machine (docs/performance.md); medians of 20 paired rounds, intervals in the report.
DEFAULT_FRAMES = 20
DEFAULT_WARMUP = 2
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


def overrides_for(variant: Variant, overrides: list[Override]) -> list[Override]:
    """What a variant runs with: blur off (the paper's setup) unless --set or the variant says
    otherwise, then the --set values, then the variant's own (the most specific wins)."""
    return [*blur_default(variant, overrides), *overrides, *variant.overrides]


def profile_scene(offscreen: Any, scene: Any, variants: list[Variant], *,
                  overrides: Sequence[Override] = (), frames: int = DEFAULT_FRAMES,
                  warmup: int = DEFAULT_WARMUP, timer: str = "auto", baseline: str = "ssao",
                  progress: bool = False) -> ProfileRun:
    """Profile `variants` (the frame without AO is added first) on `scene` (a SceneFile, its
    configuration and camera as they are) with an `OffscreenRenderer`: what `kurv profile` and
    the Python API run; `progress` shows a bar (the variant, the round, the time elapsed and
    left). The renderer's profiler is put back afterwards."""
    from kurv.effects.frame_settings import ao_radius
    from kurv.engine.profiling.profiler import create_profiler
    from kurv.engine.render.context import gl_info
    from kurv.engine.render.offscreen import HeadlessTarget

    variants = with_reference(variants)
    overrides = list(overrides)
    load_before = load_average()
    previous = offscreen.renderer.profiler
    steps = len(variants) * (max(warmup, 1) + 1 + frames)  # warm-up, allocation, timed frames
    with progress_bar("profile: calibrating the timer", steps, enabled=progress) as advance:
        profiler = create_profiler(offscreen.ctx, timer, keep_frames=None)
        offscreen.renderer.profiler = profiler
        try:
            base = offscreen.stage(scene, effect=NO_EFFECT, view="composite",
                                   overrides=overrides)  # the model posed and uploaded
            camera, size = base.camera, base.size
            configs = {v.name: offscreen.check(v.config(base.config, overrides_for(v, overrides)),
                                               camera, scene.source)
                       for v in variants}  # values: nothing is prepared again
            target = HeadlessTarget(offscreen.ctx, size)
            try:
                runs, cpu = _measure(offscreen.renderer, variants, configs, target.framebuffer,
                                     size, camera, profiler, frames, warmup, advance)
                info = gl_info(offscreen.ctx)
            finally:
                target.release()
        finally:
            profiler.close()
            offscreen.renderer.profiler = previous
    for run in runs:  # the radius each effect ran with, in world units (its own or the frame's)
        run.params["radius"] = ao_radius(configs[run.name], base.model.rest_radius, run.effect)
    return ProfileRun(
        scene=str(scene.source), size=size, frames=frames, warmup=warmup,
        timer=profiler.mode, timer_detail=profiler.describe(),
        calibration=profiler.calibration.as_dict() if profiler.calibration else None,
        device=info["renderer"], vendor=info["vendor"], gl_version=info["version"],
        camera=to_dict(camera), load=(load_before, load_average()),
        baseline=baseline, runs=runs, reference=NO_EFFECT, cpu=cpu)


def with_reference(variants: list[Variant]) -> list[Variant]:
    """The variants plus the frame without AO (first, unless listed): every AO cost is a
    difference against it."""
    if any(v.name == NO_EFFECT for v in variants):
        return variants
    return [Variant(NO_EFFECT, NO_EFFECT), *variants]


def _measure(renderer, variants: list[Variant], configs: dict[str, Any], fbo, size, camera,
             profiler, frames: int, warmup: int,
             advance: Advance) -> tuple[list[EffectRun], CpuShare | None]:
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
            advance(0, f"profile: warming up {variant.name}")
            renderer.render(fbo, size, camera, configs[variant.name])
            profiler.resolve()
            advance()
            if i == 0:
                pool_bytes[variant.name] = renderer.pool.allocated_bytes
        graphs[variant.name] = renderer.last_graph.compile()
    # Keep every variant's textures while they take turns (none is freed between its frames),
    # and allocate them all in one untimed round.
    renderer.pool.max_idle_frames = max(renderer.pool.max_idle_frames, len(variants) + 1)
    for variant in variants:
        renderer.render(fbo, size, camera, configs[variant.name])
        profiler.resolve()
        advance()
    profiler.clear()
    samples: dict[str, list] = {v.name: [] for v in variants}
    walls: dict[str, list[float]] = {v.name: [] for v in variants}
    # An accumulating variant is timed in its steady state, with last frame's history: the
    # other variants' frames between its turns leave the history invalid (they do not write
    # it), so an untimed frame of its own goes first.
    primed = {v.name: bool(getattr(configs[v.name].of(v.effect), "accumulate", False))
              for v in variants}
    before = cpu_times()
    for round_ in range(frames):
        for variant in variants:
            if primed[variant.name]:
                renderer.render(fbo, size, camera, configs[variant.name])
                profiler.resolve()
            advance(0, f"profile: round {round_ + 1}/{frames}, {variant.name}")
            t0 = time.perf_counter()
            renderer.render(fbo, size, camera, configs[variant.name])
            profiler.resolve()  # wait for this frame's results: frames never overlap
            walls[variant.name].append((time.perf_counter() - t0) * 1e3)
            samples[variant.name].append(profiler.samples[-1])
            advance()
    share = cpu_share(before, cpu_times())
    return [_effect_run(v, configs[v.name], graphs[v.name], renderer, size, samples[v.name],
                        walls[v.name], pool_bytes[v.name]) for v in variants], share


def _effect_run(variant: Variant, config: Any, compiled: Any, renderer: Any, size, samples,
                walls, pool_bytes: int) -> EffectRun:
    """What a variant's declarations say it costs: its own passes (with the blur and the
    curvature pass added on its behalf), the passes it changes (the G-buffer, which writes the
    depth and normal targets only for the effects that read them, its extras and, for an
    accumulating effect over an animated scene, its motion vectors) and the passes that consume
    its output (the composite)."""
    effect = renderer.effects[variant.effect]
    params = config.of(variant.effect)
    ao_passes = tuple(p.name for p in compiled.live if p.owner == variant.effect)
    ao_resources = {r for p in compiled.live if p.name in ao_passes for r in p.writes}
    extras = {extra.name for extra in effect.gbuffer_extras(params)}
    # The G-buffer targets the frame without AO does not write (effects/gbuffer.py): "depth"
    # and "normal" ("normal_depth" is the RGBA32F "normal").
    inputs = {*effect.gbuffer_inputs(params), *(effect.blur_inputs(params) if params.blur
                                                 else ())}
    extras |= {"normal" if name == "normal_depth" else name for name in inputs} & {"depth",
                                                                                 "normal"}
    if getattr(params, "accumulate", False):  # an animated scene's G-buffer writes motion
        extras.add("motion")
    changed = tuple(p.name for p in compiled.live
                    if p.name not in ao_passes and extras & set(p.writes))
    ao_resources |= extras
    consumers = tuple(p.name for p in compiled.live if p.name not in ao_passes
                      and p.name not in changed and ao_resources & set(p.reads.values()))
    textures = {res: (desc.describe(size), desc.nbytes(desc.resolve(size)))
                for res, desc in compiled.descs.items()}
    # a history resource (engine/render/history.py) is two textures: this frame's and last one's
    for res, desc in compiled.history.items():
        for name in (res, previous(res)):
            textures[name] = (desc.describe(size), desc.nbytes(desc.resolve(size)))
    return EffectRun(
        name=variant.name, effect=variant.effect, params=to_dict(params), samples=samples,
        wall_ms=walls, ao_passes=ao_passes, textures=textures,
        ao_textures=tuple(sorted(ao_resources & set(textures))), pool_bytes=pool_bytes,
        changed_passes=changed, consumer_passes=consumers, inapplicable=tuple(inapplicable(params)))
