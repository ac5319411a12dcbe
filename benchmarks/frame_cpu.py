"""Benchmark: the work of whole frames, as this process's CPU time, for variants side by side.

On a CPU rasteriser (Mesa llvmpipe) every pass is CPU work done by this process's threads (the
calling thread and the rasteriser's), so the process CPU time of a frame measures its cost
without the time other processes take from the machine: on a shared 2-core VM the wall-clock
timers of `kurv profile` swing with the load, the CPU time much less (caches and memory
bandwidth are still shared). Each variant is rendered in turn, round by round, as `kurv
profile` does, and each frame is read back before the next starts. Reported per variant: the
medians of CPU ms and wall ms per frame, and the CPU ms over the ``none`` frame of the same
round (the AO's cost to the frame, paired).

Run: ``python -m benchmarks.frame_cpu [SCENE.toml] [--size 1280x960] [--rounds 15]
[--effects 'none;curvature_ao;ssao[ao_resolution=half]']``; it uses only the public rendering
API, so an older commit's interpreter can run it (``OLD/.venv/bin/python benchmarks/frame_cpu.py``).
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time

DEFAULT_EFFECTS = "none;curvature_ao;curvature_ao[paper];ssao;hbao;gtao"


def main(argv: list[str] | None = None) -> int:
    from kurv.effects import pipeline, registry
    from kurv.engine.render.offscreen import OffscreenRenderer
    from kurv.engine.scene.scene_file import SceneFile
    from kurv.tools.options import default_scene
    from kurv.tools.variants import blur_default, parse_variants

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("scene", nargs="?")
    ap.add_argument("--size", default="1280x960")
    ap.add_argument("--rounds", type=int, default=15)
    ap.add_argument("--warmup", type=int, default=2)
    ap.add_argument("--effects", default=DEFAULT_EFFECTS, help="';'-separated variants")
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args(argv)
    w, h = (int(v) for v in args.size.split("x"))
    pipe = pipeline()
    scene = SceneFile.load(args.scene or default_scene(), _defaults(pipe))
    variants = parse_variants(",".join(args.effects.split(";")), registry())
    load = [os.getloadavg()[0]]
    cpu: dict[str, list[float]] = {v.name: [] for v in variants}
    wall: dict[str, list[float]] = {v.name: [] for v in variants}
    with OffscreenRenderer(pipe) as r:
        configs = {}
        for v in variants:
            settings = dict(getattr(v, "settings", ()))
            prepare = r.stage if hasattr(r, "stage") else r.configure  # stages since issue 20
            configs[v.name] = prepare(scene, size=(w, h), effect=v.effect, view="composite",
                                      overrides=[*blur_default(v, []), *v.overrides],
                                      **settings)
        if hasattr(r, "stage"):
            camera = configs[variants[0].name].camera

            def draw(v):
                r.render(configs[v.name].with_camera(camera))
        else:
            camera = r.camera

            def draw(v):
                r.config, r.camera = configs[v.name], camera
                r.render()
        for rnd in range(args.warmup + args.rounds):
            for v in variants:
                r.ctx.finish()
                t0, c0 = time.perf_counter(), time.process_time()
                draw(v)
                if rnd >= args.warmup:
                    wall[v.name].append((time.perf_counter() - t0) * 1e3)
                    cpu[v.name].append((time.process_time() - c0) * 1e3)
    load.append(os.getloadavg()[0])
    names = [v.name for v in variants]
    reference = cpu.get("none")
    print(f"{scene.source.name if scene.source else 'scene'} {w}x{h}, {args.rounds} rounds, "
          f"load average {load[0]:.2f} before, {load[1]:.2f} after")
    print(f"{'variant':40s} {'CPU ms':>8s} {'wall ms':>8s} {'CPU - none':>10s}")
    result = {}
    for name in names:
        delta = (statistics.median(c - n for c, n in zip(cpu[name], reference, strict=True))
                 if reference else float("nan"))
        result[name] = {"cpu_ms": statistics.median(cpu[name]),
                        "wall_ms": statistics.median(wall[name]), "cpu_minus_none_ms": delta}
        print(f"{name:40s} {result[name]['cpu_ms']:8.1f} {result[name]['wall_ms']:8.1f} "
              f"{delta:10.1f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"size": [w, h], "rounds": args.rounds, "load_average": load,
                       "variants": result}, f, indent=1)
    return 0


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
