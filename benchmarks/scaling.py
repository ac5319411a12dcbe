"""Cost curves: how kurv's frame, its AO effects and its loader grow with the scene.

    python -m benchmarks.scaling --quick            # a few points per curve, minutes
    python -m benchmarks.scaling --out perf/scaling # the full curves (1e5 to 3e7 triangles)

Four curves, each point measured in a child process of its own (its peak resident memory,
VmHWM, is then its own; a 30-million-triangle model does not stay in the next point's memory):

  * triangles: the displaced sphere of tests/scale_models.py, 1e5 to 3e7 triangles, 640x480;
  * resolution: the bundled dragon (100,000 triangles), 320x240 to 2560x1440;
  * nodes: about 1e6 triangles split over 1 to 10,000 nodes (tests/scale_models.py
    `instanced_grid`, four materials: the nodes of one mesh are drawn instanced);
  * load: each model's load time and the loader's peak memory against its file size (from the
    triangle and node curves' models).

Frame time and AO cost per effect are `kurv profile`'s (tools/profile.py: median frame, and
the AO cost against the frame without AO rendered beside it). The results go to
``scaling.json``, one PNG per curve (matplotlib) and markdown tables on stdout, each labelled
with the device, the load average and the other processes' CPU share.
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

EFFECTS = ("curvature_ao", "ssao", "hbao", "gtao")
FULL = {"triangles": [100_000, 300_000, 1_000_000, 3_000_000, 10_000_000, 30_000_000],
        "resolution": [(320, 240), (640, 480), (1280, 960), (2560, 1440)],
        "nodes": [1, 10, 100, 1_000, 10_000]}
QUICK = {"triangles": [100_000, 300_000, 1_000_000], "resolution": [(320, 240), (640, 480)],
         "nodes": [1, 100, 1_000]}
NODE_CURVE_TRIANGLES = 1_000_000
SIZE = (640, 480)

# One point: load the model (timed, peak memory), then profile the effects on it.
_POINT = textwrap.dedent("""
    import json, sys, time
    def peak():
        with open('/proc/self/status') as status:
            return int(next(l.split()[1] for l in status if l.startswith('VmHWM:'))) * 1024
    import kurv
    from kurv.engine.scene.loader import load_model
    model, width, height, frames, warmup = sys.argv[1], *map(int, sys.argv[2:6])
    effects = sys.argv[6].split(',')
    base = peak()
    start = time.perf_counter()
    scene = load_model(model) if model != '-' else None
    load_s = time.perf_counter() - start
    loaded = peak()
    del scene
    with kurv.open(None if model == '-' else model, size=(width, height),
                   report=lambda line: None) as session:
        start = time.perf_counter()
        session.render()
        first_frame_s = time.perf_counter() - start
        report = session.profile(effects, frames=frames, warmup=warmup).report
    print(json.dumps({"load_s": load_s, "load_peak_bytes": loaded - base,
                      "process_peak_bytes": peak(), "first_frame_s": first_frame_s,
                      "report": report}))
""")


def _point(model: str, size: tuple[int, int], frames: int, warmup: int,
           effects: tuple[str, ...]) -> dict:
    """Measure one model at one size in a child process."""
    proc = subprocess.run(
        ["nice", "-n", "10", sys.executable, "-c", _POINT, model, str(size[0]), str(size[1]),
         str(frames), str(warmup), ",".join(effects)],
        capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise SystemExit(f"scaling: {model} at {size[0]}x{size[1]} failed:\n{proc.stderr}")
    out = json.loads(proc.stdout.strip().splitlines()[-1])
    out["file_bytes"] = os.path.getsize(model) if model != "-" else None
    return out


def _frames_for(triangles: int, quick: bool) -> tuple[int, int]:
    """(frames, warmup) of a point: fewer for the big models, whose frames take seconds."""
    if quick:
        return 5, 1
    return (3, 1) if triangles >= 10_000_000 else (8, 2)


def measure(quick: bool, folder: Path, effects: tuple[str, ...],
            log=print) -> dict:
    """Every curve's points (see the module doc)."""
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "tests"))
    from scale_models import displaced_sphere, instanced_grid, sphere_grid

    grid = QUICK if quick else FULL
    results: dict = {"quick": quick, "effects": list(effects), "size": list(SIZE),
                     "triangles": [], "resolution": [], "nodes": []}
    for triangles in grid["triangles"]:
        path = folder / f"sphere-{triangles}.glb"
        displaced_sphere(path, triangles)
        rings, segments = sphere_grid(triangles)
        point = _point(str(path), SIZE, *_frames_for(triangles, quick), effects)
        point["triangles"] = 2 * segments * (rings - 1)
        results["triangles"].append(point)
        log(f"triangles {point['triangles']}: load {point['load_s']:.1f} s, "
            f"{point['load_peak_bytes'] / 2**20:.0f} MiB")
        path.unlink()
    for size in grid["resolution"]:
        point = _point("-", size, *_frames_for(0, quick), effects)
        point["size"] = list(size)
        results["resolution"].append(point)
        log(f"resolution {size[0]}x{size[1]}: none frame "
            f"{point['report']['effects']['none']['frame_ms']:.1f} ms")
    for nodes in grid["nodes"]:
        path = folder / f"grid-{nodes}.glb"
        instanced_grid(path, nodes, triangles=max(20, NODE_CURVE_TRIANGLES // nodes))
        point = _point(str(path), SIZE, *_frames_for(NODE_CURVE_TRIANGLES, quick), effects)
        point["nodes"] = nodes
        results["nodes"].append(point)
        log(f"nodes {nodes}: load {point['load_s']:.2f} s")
        path.unlink()
    return results


def _label(points: list[dict]) -> str:
    """The device, and the machine's load over a curve's points (1-minute load average before
    each point's timed rounds, and the other processes' CPU share during them)."""
    reports = [p["report"] for p in points]
    loads = [(r.get("load_average") or {}).get("before", [0])[0] for r in reports]
    shares = [(r.get("cpu") or {}).get("other_share", 0) for r in reports]
    return (f"{reports[0]['device']}, load average {min(loads):.1f} to {max(loads):.1f}, "
            f"other processes {min(shares):.0%} to {max(shares):.0%} of the CPU")


def tables(results: dict) -> str:
    """Markdown tables of every curve."""
    effects = results["effects"]
    out = []
    head = ("| {} | frame without AO ms | " + " | ".join(f"{e} AO cost ms" for e in effects)
            + " | load s | loader peak MiB | file MiB |")
    rule = "|---" * (5 + len(effects)) + "|"
    for curve, column in (("triangles", "triangles"), ("resolution", "size"),
                          ("nodes", "nodes")):
        points = results[curve]
        if not points:
            continue
        out += [f"**{curve}** ({_label(points)}; {results['size'][0]}x{results['size'][1]} "
                "unless the size varies)", "", head.format(column), rule]
        for p in points:
            e = p["report"]["effects"]
            key = "x".join(map(str, p["size"])) if curve == "resolution" else f"{p[column]:,}"
            file_mib = f"{p['file_bytes'] / 2**20:.1f}" if p["file_bytes"] else "-"
            load = (f"{p['load_s']:.2f} | {p['load_peak_bytes'] / 2**20:.0f}"
                    if p["file_bytes"] else "- | -")
            out.append(f"| {key} | {e['none']['frame_ms']:.1f} | "
                       + " | ".join(f"{e[x]['ao_cost_ms']:.1f}" if x in e else "-"
                                    for x in effects)
                       + f" | {load} | {file_mib} |")
        out.append("")
    return "\n".join(out)


def plots(results: dict, folder: Path) -> list[Path]:
    """One PNG per curve: frame time and AO costs (log-log), and load time and peak memory
    against file size."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    written = []
    curves = (("triangles", "triangles", lambda p: p["triangles"]),
              ("resolution", "pixels", lambda p: p["size"][0] * p["size"][1]),
              ("nodes", "nodes (about 1e6 triangles in all)", lambda p: p["nodes"]))
    for curve, xlabel, x_of in curves:
        points = results[curve]
        if not points:
            continue
        fig, ax = plt.subplots(figsize=(7, 4.5), dpi=100)
        xs = [x_of(p) for p in points]
        ax.plot(xs, [p["report"]["effects"]["none"]["frame_ms"] for p in points], "k-o",
                label="frame without AO")
        for effect in results["effects"]:
            ys = [p["report"]["effects"].get(effect, {}).get("ao_cost_ms") for p in points]
            ax.plot(xs, [y if y and y > 0 else float("nan") for y in ys], "-o",
                    label=f"{effect} AO cost")
        ax.set(xscale="log", yscale="log", xlabel=xlabel, ylabel="ms per frame",
               title=f"kurv: cost against {curve}")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.text(0.01, 0.01, _label(points), fontsize=7)
        fig.tight_layout(rect=(0, 0.03, 1, 1))
        path = folder / f"scaling-{curve}.png"
        fig.savefig(path)
        plt.close(fig)
        written.append(path)
    loads = [p for p in results["triangles"] + results["nodes"] if p["file_bytes"]]
    if loads:
        fig, ax = plt.subplots(figsize=(7, 4.5), dpi=100)
        mib = [p["file_bytes"] / 2**20 for p in loads]
        ax.plot(mib, [p["load_s"] for p in loads], "o", label="load time s")
        ax.plot(mib, [p["load_peak_bytes"] / 2**30 for p in loads], "s",
                label="loader peak GiB")
        ax.set(xscale="log", yscale="log", xlabel="file MiB", title="kurv: loading")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
        fig.text(0.01, 0.01, _label(loads), fontsize=7)
        fig.tight_layout(rect=(0, 0.03, 1, 1))
        path = folder / "scaling-load.png"
        fig.savefig(path)
        plt.close(fig)
        written.append(path)
    return written


def main(argv: list[str] | None = None) -> int:
    """Measure, then write the JSON, the plots and the tables."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--quick", action="store_true", help="a few points per curve")
    parser.add_argument("--out", type=Path, default=Path("perf/scaling"),
                        help="folder for scaling.json and the PNGs (default perf/scaling)")
    parser.add_argument("--effects", default=",".join(EFFECTS),
                        help=f"AO effects, comma-separated (default {','.join(EFFECTS)})")
    parser.add_argument("--from-json", type=Path, metavar="PATH",
                        help="redraw the plots and tables of an earlier run")
    args = parser.parse_args(argv)
    args.out.mkdir(parents=True, exist_ok=True)
    if args.from_json:
        results = json.loads(args.from_json.read_text())
    else:
        start = time.perf_counter()
        with tempfile.TemporaryDirectory() as folder:
            results = measure(args.quick, Path(folder), tuple(args.effects.split(",")),
                              log=lambda line: print(line, file=sys.stderr, flush=True))
        results["seconds"] = time.perf_counter() - start
        (args.out / "scaling.json").write_text(json.dumps(results, indent=1) + "\n")
    for path in plots(results, args.out):
        print(f"wrote {path}", file=sys.stderr)
    print(tables(results))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
