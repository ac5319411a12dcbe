"""Benchmark: what profiling costs, and what the graph executor itself costs per frame.

Targets (issue 5): profiling overhead in GPU mode below 2% of the frame; the executor's own
Python time below 0.5 ms per frame for a 10-pass frame.

1. Executor: a 10-pass frame of trivial passes (each binds the previous pass's 64x64 texture and
   its own framebuffer, draws nothing), declared, compiled and executed every frame as the
   renderer does, with profiling off and on (each timer's CPU cost per frame).
2. Overhead: frames of real work, each timed end to end (ctx.finish() before and after) with the
   profiler off and on, alternating frame by frame: the dragon scene (G-buffer, the AO effect if
   given, composite) and a 10-pass chain of workload passes.

Run: ``python -m benchmarks.profiler_overhead [--frames 40] [--size 640x480] [--effect ssao]``.
Other processes on the machine add noise: the load average is printed before and after.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

from rich.console import Console
from rich.table import Table

from kurv.effects import default_config, pipeline
from kurv.engine.config import parse_size
from kurv.engine.profiling.profiler import create_profiler
from kurv.engine.profiling.workload import add_workload_pass
from kurv.engine.render.context import RenderContext, create_headless_context, gl_info
from kurv.engine.render.graph import NullProfiler, RenderGraph
from kurv.engine.render.resources import GLAllocator, TextureDesc, TexturePool
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.options import default_scene

PASSES = 10
TRIVIAL_SIZE = (64, 64)


def _trivial_frame(target) -> RenderGraph:
    graph = RenderGraph(TRIVIAL_SIZE)
    graph.import_target("screen", target, TRIVIAL_SIZE)
    previous = None
    for i in range(PASSES):
        last = i == PASSES - 1
        output = "screen" if last else f"t{i}"
        graph.add_pass(f"pass{i}", reads={"u_input": previous} if previous else None,
                       writes={output: None if last else TextureDesc(1, "f2")},
                       run=lambda pc: None,
                       program={} if previous else None)  # no sampler uniform to set
        previous = output
    return graph


def executor_time(ctx, profiler, frames: int) -> tuple[float, float]:
    """Median ms per frame: (declare + compile, execute) of the 10 trivial passes."""
    pool = TexturePool(GLAllocator(ctx))
    target = ctx.framebuffer(color_attachments=[ctx.texture(TRIVIAL_SIZE, 4)])
    build, run = [], []
    for _ in range(frames):
        t0 = time.perf_counter()
        graph = _trivial_frame(target)
        graph.compile()
        t1 = time.perf_counter()
        profiler.begin_frame()
        graph.execute(ctx, pool, profiler)
        profiler.end_frame()
        pool.end_frame()
        t2 = time.perf_counter()
        build.append((t1 - t0) * 1e3)
        run.append((t2 - t1) * 1e3)
        profiler.resolve(max_pending=2)
    ctx.finish()
    pool.clear()
    return statistics.median(build), statistics.median(run)


def _workload_frame(rc, target, size, iterations):
    graph = RenderGraph(size)
    graph.import_target("screen", target, size)
    previous = None
    for i in range(PASSES):
        last = i == PASSES - 1
        previous = add_workload_pass(graph, rc, f"work{i}", iterations,
                                     output="screen" if last else None,
                                     desc=None if last else TextureDesc(4, "f1"), source=previous)
    return graph


def overhead(ctx, render_frame, profiler, frames: int) -> dict[str, float]:
    """Fenced wall ms per frame with profiling off and on, alternating frame by frame.

    Returns:
        median and minimum off and on, and the median of the paired differences on - off
        (pairing adjacent frames cancels slow changes of load; the minimum is the frame that
        other processes disturbed least).
    """
    off, on = [], []
    null = NullProfiler()
    for _ in range(3):
        render_frame(null)
    for _ in range(frames):
        for prof, out in ((null, off), (profiler, on)):
            ctx.finish()
            t0 = time.perf_counter()
            render_frame(prof)
            ctx.finish()
            out.append((time.perf_counter() - t0) * 1e3)
            prof.resolve()
    return {"off": statistics.median(off), "on": statistics.median(on),
            "paired": statistics.median(b - a for a, b in zip(off, on, strict=True)),
            "min_off": min(off), "min_on": min(on)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--size", default="640x480")
    parser.add_argument("--effect", default="none", help="AO effect in the dragon frame")
    parser.add_argument("--iterations", type=int, default=8,
                        help="loop iterations per pixel of each workload pass")
    args = parser.parse_args()
    size = parse_size(args.size)
    console = Console(width=120)
    load_before = os.getloadavg()
    ctx = create_headless_context()
    rc = RenderContext(ctx)
    modes = {"off": NullProfiler()}
    auto = create_profiler(ctx, "auto")
    modes.update({m: create_profiler(ctx, m) for m in ("elapsed", "timestamp", "fenced")})
    console.print(f"device: {gl_info(ctx)['renderer']}; auto mode: {auto.describe()}")

    table = Table(title=f"executor, {PASSES} trivial passes per frame (median ms per frame)")
    for col in ("profiler", "declare + compile", "execute", "total"):
        table.add_column(col, justify="left" if col == "profiler" else "right")
    for name, prof in modes.items():
        build, run = executor_time(ctx, prof, 2000 if name != "fenced" else 300)
        table.add_row(name, f"{build:.3f}", f"{run:.3f}", f"{build + run:.3f}")
    console.print(table)

    from kurv.engine.render.offscreen import OffscreenRenderer

    offscreen = OffscreenRenderer(pipeline(), ctx)
    stage = offscreen.stage(SceneFile.load(default_scene(), default_config()), size=size,
                            effect=args.effect, view="composite")
    target = ctx.framebuffer(color_attachments=[ctx.texture(size, 4)])
    renderer = offscreen.renderer
    pool = TexturePool(GLAllocator(ctx))

    def dragon(prof):
        renderer.profiler = prof
        renderer.render(target, size, stage.camera, stage.config)

    def workload(prof):
        prof.begin_frame()
        _workload_frame(rc, target, size, args.iterations).execute(ctx, pool, prof)
        prof.end_frame()
        pool.end_frame()

    table = Table(title=f"profiling overhead at {size[0]}x{size[1]} (median fenced ms per frame)")
    for col in ("frame", "profiler", "off", "on", "paired on - off", "overhead", "min off",
                "min on", "overhead (min)"):
        table.add_column(col, justify="left" if col in ("frame", "profiler") else "right")
    frames = {f"dragon ({args.effect})": dragon, f"{PASSES} workload passes": workload}
    for label, render_frame in frames.items():
        for mode in ("timestamp", "elapsed", "fenced"):
            r = overhead(ctx, render_frame, modes[mode], args.frames)
            table.add_row(label, mode, f"{r['off']:.2f}", f"{r['on']:.2f}",
                          f"{r['paired']:+.2f}", f"{r['paired'] / r['off']:+.1%}",
                          f"{r['min_off']:.2f}", f"{r['min_on']:.2f}",
                          f"{r['min_on'] / r['min_off'] - 1:+.1%}")
    console.print(table)
    console.print(f"load average: {load_before} before, {os.getloadavg()} after")


if __name__ == "__main__":
    main()
