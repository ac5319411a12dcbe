"""The results of `kurv profile`: statistics, the table, and the JSON, CSV, plot and trace files.

`summarise()` turns the raw samples of a `ProfileRun` into the documented JSON document; the
table is printed from that document, so the screen and the file always agree.

Two measures of what an effect costs (docs/performance.md, "Reading the report"):
  * the AO passes: the passes the effect adds to the frame, summed per frame;
  * the AO cost: per round, the effect's frame against the reference frame without AO
    (``none``) rendered next to it: its own passes plus the change of every other pass it
    declares differently (the G-buffer writing an extra target for it). This covers work an
    effect moves into other passes, and is what the ratios use. Passes that consume the AO
    (the composite reading ``ao``) change in the same way for every effect: their change is
    reported but not counted, and the plain frame-time difference is reported beside. All files are
rendered in memory first and written atomically (engine/output.py), after every effect ran.

The report says when its numbers are not to be trusted (`honesty_warning`): one warning line
when the 95% confidence interval of an AO cost reaches zero or below (the differences are
within the noise), or when other processes took more than `BUSY_SHARE` of the machine's CPU
during the timed rounds (engine/profiling/cpu_load.py), suggesting more ``--frames``.
"""

from __future__ import annotations

import csv
import io
import json
import os
import sys
from dataclasses import dataclass
from typing import Any

import numpy as np
from rich.console import Console
from rich.table import Table

from kurv.engine.errors import say
from kurv.engine.output import OutputBatch, atomic_path, write_text
from kurv.engine.profiling.cpu_load import CpuShare
from kurv.engine.profiling.profiler import FrameSample
from kurv.tools.printing import markup

MIB = 1024 * 1024
BUSY_SHARE = 0.25  # other processes' share of all CPUs above which timings are called noisy


@dataclass
class EffectRun:
    """The measurements of one effect variant.

    Attributes:
        name: the variant's label (``hbao[directions=4,steps=4]``).
        effect: the registry name of its effect ("none" for no AO).
        params: the effect's parameters as run.
        samples: one `FrameSample` per timed frame.
        wall_ms: per frame, the wall time from the start of rendering to its results.
        ao_passes: the passes the effect adds to the frame (all but G-buffer and composite).
        textures: per live transient texture, its format and bytes (from its descriptor).
        ao_textures: the textures the AO passes write, and the extra ones the variant has other
            passes write (the G-buffer's ``curvature``).
        pool_bytes: bytes the texture pool held after one frame of this variant alone (with
            reuse between passes).
        changed_passes: passes of the frame without AO that this variant declares differently
            (other reads, targets or program), other than the consumers: counted in the AO cost.
        consumer_passes: changed passes that read what the AO passes write (the composite).
        inapplicable: the parameters in `params` that had no effect in this configuration
            (engine/params.py `Applies`; none's radius and blur, ...).
    """

    name: str
    effect: str
    params: dict[str, Any]
    samples: list[FrameSample]
    wall_ms: list[float]
    ao_passes: tuple[str, ...]
    textures: dict[str, tuple[str, int]]
    ao_textures: tuple[str, ...]
    pool_bytes: int
    changed_passes: tuple[str, ...] = ()
    consumer_passes: tuple[str, ...] = ()
    inapplicable: tuple[str, ...] = ()


@dataclass
class ProfileRun:
    """One `kurv profile` run: the set-up and every variant's measurements.

    The runs' samples are in rounds: every run's i-th frame was rendered in round i, next to
    the `reference` run's (the frame without AO), which the AO costs are paired with.
    """

    scene: str
    size: tuple[int, int]
    frames: int
    warmup: int
    timer: str
    timer_detail: str
    calibration: dict[str, Any] | None
    device: str
    vendor: str
    gl_version: str
    camera: dict[str, Any]
    load: tuple[list[float], list[float]]
    baseline: str
    runs: list[EffectRun]
    reference: str | None = None
    cpu: CpuShare | None = None  # shares of the CPU during the timed rounds (None: unknown)


def load_average() -> list[float]:
    """The 1, 5 and 15 minute load averages (other processes share the rasteriser's cores)."""
    try:
        return [round(x, 2) for x in os.getloadavg()]
    except OSError:
        return []


def _stats(values: list[float]) -> dict[str, float]:
    v = np.asarray(values, dtype=float)
    return {"median_ms": float(np.median(v)), "p95_ms": float(np.percentile(v, 95)),
            "mean_ms": float(v.mean())}


def median_interval(values: list[float], level: float = 0.95) -> tuple[float, float]:
    """A distribution-free confidence interval of the median (binomial order statistics)."""
    from scipy.stats import binom  # slow to import: only when a report is made

    v = np.sort(np.asarray(values, dtype=float))
    k = int(binom.ppf((1 - level) / 2, len(v), 0.5))  # 1-based rank of the lower bound
    k = max(k, 1)
    return float(v[k - 1]), float(v[len(v) - k])


def _paired_cost(run: EffectRun, ref: EffectRun | None) -> dict[str, Any]:
    """The AO cost: per round, the run's own passes plus each changed pass's time minus the
    reference's in the same round; the consumers' changes and the plain frame-time difference
    beside it."""
    if ref is None or len(ref.samples) != len(run.samples):
        return {"ao_cost_ms": None, "ao_cost_p95_ms": None, "ao_cost_mean_ms": None,
                "ao_cost_ci_ms": None, "frame_delta_ms": None, "changed_passes": {},
                "consumer_passes": {}}
    pairs = list(zip(run.samples, ref.samples, strict=True))

    def deltas(names: tuple[str, ...]) -> dict[str, list[float]]:
        return {name: [f.pass_ms(name) - g.pass_ms(name) for f, g in pairs] for name in names}

    changed = deltas(run.changed_passes)
    cost = [sum(f.pass_ms(n) for n in run.ao_passes) + sum(d[i] for d in changed.values())
            for i, (f, _) in enumerate(pairs)]
    stats = _stats(cost)
    return {
        "ao_cost_ms": stats["median_ms"], "ao_cost_p95_ms": stats["p95_ms"],
        "ao_cost_mean_ms": stats["mean_ms"], "ao_cost_ci_ms": list(median_interval(cost)),
        "frame_delta_ms": float(np.median([f.gpu_ms - g.gpu_ms for f, g in pairs])),
        "changed_passes": {name: float(np.median(d)) for name, d in changed.items()},
        "consumer_passes": {name: float(np.median(d))
                            for name, d in deltas(run.consumer_passes).items()},
    }


def _effect_summary(run: EffectRun, ref: EffectRun | None) -> dict[str, Any]:
    names = list(dict.fromkeys(p.name for f in run.samples for p in f.passes))
    passes = {}
    for name in names:
        found = [p for f in run.samples for p in f.passes if p.name == name]
        passes[name] = {**_stats([p.gpu_ms for p in found]),
                        "cpu_ms": float(np.mean([p.cpu_ms for p in found]))}
    ao = [sum(f.pass_ms(name) for name in run.ao_passes) for f in run.samples]
    frame = [f.gpu_ms for f in run.samples]
    ao_stats, frame_stats = _stats(ao), _stats(frame)
    return {
        "effect": run.effect,
        "params": run.params,
        "inapplicable_params": list(run.inapplicable),
        "passes": passes,
        "ao_passes": list(run.ao_passes),
        "ao_ms": ao_stats["median_ms"],
        "ao_p95_ms": ao_stats["p95_ms"],
        "ao_mean_ms": ao_stats["mean_ms"],
        **_paired_cost(run, ref),
        "frame_ms": frame_stats["median_ms"],
        "frame_p95_ms": frame_stats["p95_ms"],
        "frame_mean_ms": frame_stats["mean_ms"],
        "cpu_frame_ms": float(np.mean([f.cpu_ms for f in run.samples])),
        "wall_ms": float(np.median(run.wall_ms)),
        "texture_bytes": sum(b for _, b in run.textures.values()),
        "ao_texture_bytes": sum(run.textures[r][1] for r in run.ao_textures),
        "pool_bytes": run.pool_bytes,
        "textures": {r: {"format": f, "bytes": b} for r, (f, b) in run.textures.items()},
    }


def summarise(result: ProfileRun) -> dict[str, Any]:
    """The JSON document of a run (documented in docs/performance.md)."""
    ref = next((r for r in result.runs if r.name == result.reference), None)
    effects = {run.name: _effect_summary(run, ref) for run in result.runs}
    base = effects.get(result.baseline)
    for entry in effects.values():
        entry["ao_ratio"] = _ratio(entry["ao_cost_ms"], base["ao_cost_ms"] if base else None)
        entry["ao_passes_ratio"] = _ratio(entry["ao_ms"], base["ao_ms"] if base else None)
        entry["frame_ratio"] = entry["frame_ms"] / base["frame_ms"] if base else None
    return {
        "device": result.device, "vendor": result.vendor, "gl_version": result.gl_version,
        "timer": result.timer, "timer_detail": result.timer_detail,
        "timer_calibration": result.calibration,
        "size": list(result.size), "frames": result.frames, "warmup": result.warmup,
        "scene": result.scene, "camera": result.camera,
        "load_average": {"before": result.load[0], "after": result.load[1]},
        "cpu": {**result.cpu.as_dict(), "cores": os.cpu_count()} if result.cpu else None,
        "baseline": result.baseline if base is not None else None,
        "reference": ref.name if ref is not None else None,
        "effects": effects,
    }


def _ratio(value: float | None, base: float | None) -> float | None:
    return value / base if value is not None and base else None


def _ms(x: float | None) -> str:
    return "-" if x is None else f"{x:.2f}"


def interval(ci: list[float] | tuple[float, float] | None) -> str:
    """A confidence interval as ``[a, b]`` (ms), or "-"."""
    return "-" if not ci else f"[{ci[0]:.2f}, {ci[1]:.2f}]"


def honesty_warning(doc: dict[str, Any]) -> str | None:
    """One line saying why the numbers of a run are noisy, or None when nothing says so.

    Reasons: an AO cost whose 95% confidence interval includes zero or negative values (the
    frame without AO, the reference, is not an AO cost and is left out), and other processes
    taking more than `BUSY_SHARE` of the CPU during the timed rounds.
    """
    unsure = [name for name, e in doc["effects"].items()
              if name != doc.get("reference") and e.get("ao_cost_ci_ms")
              and e["ao_cost_ci_ms"][0] <= 0]
    reasons = []
    if unsure:
        intervals = ", ".join(f"{name} {interval(doc['effects'][name]['ao_cost_ci_ms'])}"
                              for name in unsure)
        reasons.append(f"the 95% confidence interval of the AO cost includes zero or less "
                       f"({intervals} ms)")
    cpu = doc.get("cpu")
    if cpu and cpu["other_share"] > BUSY_SHARE:
        reasons.append(f"other processes took {cpu['other_share']:.0%} of the CPU during the "
                       f"timed frames (more than {BUSY_SHARE:.0%})")
    if not reasons:
        return None
    return (f"warning: {' and '.join(reasons)}: these timings are noisy; run again with more "
            f"--frames (now {doc['frames']}, e.g. --frames {4 * doc['frames']}) on a quieter "
            "machine")


REPORT_WIDTH = 80  # columns the tables fit, on a terminal and in a file (every number shown)


def print_report(doc: dict[str, Any], console: Console | None = None) -> None:
    """The per-pass table and the per-effect summary, each fitting `REPORT_WIDTH` columns: the
    passes one effect at a time (a row naming the effect, its passes indented under it), the
    summary split into three tables (AO cost, frame, texture memory). --json has it all."""
    console = console or Console(width=min(Console().width, REPORT_WIDTH)
                                 if sys.stdout.isatty() else REPORT_WIDTH)
    w, h = doc["size"]
    base, ref = doc["baseline"], doc["reference"]
    console.print(f"[bold]kurv profile[/bold] {markup(doc['scene'])} at {w}x{h}, {doc['frames']} "
                  f"frames after {doc['warmup']} warm-up, per effect")
    console.print(markup(f"device: {doc['device']} ({doc['vendor']}), {doc['gl_version']}"))
    console.print(markup(f"timer: {doc['timer_detail']}"))
    load = doc["load_average"]
    console.print(markup(f"load average: {load['before']} before, {load['after']} after"))
    cpu = doc.get("cpu")
    if cpu:
        console.print(f"CPU during the timed frames: this process {cpu['own_share']:.0%}, "
                      f"other processes {cpu['other_share']:.0%} (of {cpu['cores']} cores)")
    console.print(_passes_table(doc))
    for table in _summary_tables(doc):
        console.print(table)
    if ref:
        console.print(markup(f"AO cost = own passes + changed passes - {ref}, paired per round"
                             + (f"; base = {base}" if base else "")))


def _table(title: str, columns: list[str]) -> Table:
    """A report table: the first column left-aligned and never wrapped, numbers right."""
    table = Table(title=title, title_justify="left")
    for i, col in enumerate(columns):
        table.add_column(col, justify="left" if i == 0 else "right", no_wrap=True)
    return table


def _passes_table(doc: dict[str, Any]) -> Table:
    ref = doc["reference"]
    passes = _table("GPU time per pass (ms)", ["effect / pass", "median", "p95", "mean", "CPU"])
    for name, e in doc["effects"].items():
        passes.add_row(f"[bold]{markup(name)}[/bold]", "", "", "", "")
        for pname, p in e["passes"].items():
            passes.add_row(f"  {markup(pname)}", _ms(p["median_ms"]), _ms(p["p95_ms"]),
                           _ms(p["mean_ms"]), _ms(p["cpu_ms"]))
        passes.add_row("  [bold]AO passes[/bold]", _ms(e["ao_ms"]), _ms(e["ao_p95_ms"]),
                       _ms(e["ao_mean_ms"]), "")
        for pname, delta in e["changed_passes"].items():
            passes.add_row(f"  {markup(pname)} - {markup(ref)}", _ms(delta), "", "", "")
        passes.add_row("  [bold]AO cost[/bold]", _ms(e["ao_cost_ms"]), _ms(e["ao_cost_p95_ms"]),
                       _ms(e["ao_cost_mean_ms"]), "")
        for pname, delta in e["consumer_passes"].items():
            passes.add_row(f"  {markup(pname)} - {markup(ref)} (reads AO)", _ms(delta), "", "",
                           "")
        if e["frame_delta_ms"] is not None and ref != name:
            passes.add_row(f"  frame - {markup(ref)}", _ms(e["frame_delta_ms"]), "", "", "")
        passes.add_row("  [bold]frame[/bold]", _ms(e["frame_ms"]), _ms(e["frame_p95_ms"]),
                       _ms(e["frame_mean_ms"]), _ms(e["cpu_frame_ms"]), end_section=True)
    return passes


def _summary_tables(doc: dict[str, Any]) -> list[Table]:
    base = doc["baseline"]
    cost = _table("AO cost per effect (medians, ms)",
                  ["effect", "AO cost", "95% CI", *([f"/ {base}"] if base else [])])
    frame = _table("AO passes and frame per effect (medians)",
                   ["effect", "AO passes ms", "frame ms", "fps", *([f"/ {base}"] if base else [])])
    memory = _table("texture memory per effect (MiB)", ["effect", "textures", "AO", "pool"])
    for name, e in doc["effects"].items():
        label = markup(name)
        cost.add_row(label, _ms(e["ao_cost_ms"]), interval(e["ao_cost_ci_ms"]),
                     *([_ms(e["ao_ratio"])] if base else []))
        frame.add_row(label, _ms(e["ao_ms"]), _ms(e["frame_ms"]), f"{1000 / e['frame_ms']:.1f}",
                      *([_ms(e["frame_ratio"])] if base else []))
        memory.add_row(label, f"{e['texture_bytes'] / MIB:.1f}",
                       f"{e['ao_texture_bytes'] / MIB:.1f}", f"{e['pool_bytes'] / MIB:.1f}")
    return [cost, frame, memory]


def csv_text(result: ProfileRun) -> str:
    """Every sample: one row per effect, frame and pass."""
    out = io.StringIO()
    writer = csv.writer(out, lineterminator="\n")
    writer.writerow(["effect", "frame", "pass", "gpu_ms", "cpu_ms", "gpu_start_ms"])
    for run in result.runs:
        for k, frame in enumerate(run.samples):
            for p in frame.passes:
                start = "" if p.gpu_start_ms is None else f"{p.gpu_start_ms:.4f}"
                writer.writerow([run.name, k, p.name, f"{p.gpu_ms:.4f}", f"{p.cpu_ms:.4f}",
                                 start])
    return out.getvalue()


def trace_events(result: ProfileRun) -> dict[str, Any]:
    """The Chrome trace event format: one complete ("X") event per pass per frame.

    Each effect is a thread of one process. Events sit at their GPU start times where the timer
    knows them (timestamp, fenced) and back to back from the frame's start otherwise (elapsed).
    """
    origin = min((f.cpu_start_ms for r in result.runs for f in r.samples), default=0.0)
    events: list[dict[str, Any]] = [{"name": "process_name", "ph": "M", "pid": 1,
                                     "args": {"name": f"kurv profile: {result.device}"}}]
    for tid, run in enumerate(result.runs, start=1):
        events.append({"name": "thread_name", "ph": "M", "pid": 1, "tid": tid,
                       "args": {"name": run.name}})
        for k, frame in enumerate(run.samples):
            cursor = frame.cpu_start_ms
            for p in frame.passes:
                start = p.gpu_start_ms if p.gpu_start_ms is not None else cursor
                cursor = start + p.gpu_ms
                events.append({
                    "name": p.name, "cat": "gpu", "ph": "X", "pid": 1, "tid": tid,
                    "ts": round((start - origin) * 1e3, 3), "dur": round(p.gpu_ms * 1e3, 3),
                    "args": {"frame": k, "gpu_ms": p.gpu_ms, "cpu_ms": p.cpu_ms},
                })
    return {"traceEvents": events, "displayTimeUnit": "ms",
            "otherData": {"timer": result.timer, "size": list(result.size),
                          "scene": result.scene}}


def _stack_order(orders: list[list[str]]) -> list[str]:
    """Pass names bottom to top: by their mean relative position in the frames that run them
    (the G-buffer first, the AO passes in the middle, the composite last)."""
    positions: dict[str, list[float]] = {}
    for order in orders:
        for i, name in enumerate(order):
            positions.setdefault(name, []).append(i / max(1, len(order) - 1))
    return sorted(positions, key=lambda name: float(np.mean(positions[name])))


def plot_png(doc: dict[str, Any], path: str, batch: OutputBatch | None = None) -> None:
    """A stacked bar chart: one bar per effect, one segment per pass (median GPU ms); renamed
    into place at the end of `batch` when given."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(doc["effects"])
    passes = _stack_order([list(e["passes"]) for e in doc["effects"].values()])
    fig, ax = plt.subplots(figsize=(max(6.0, 1.3 * len(names) + 2), 4.8), dpi=110)
    bottom = np.zeros(len(names))
    colours = plt.get_cmap("tab20")
    for i, pname in enumerate(passes):
        values = np.array([e["passes"].get(pname, {}).get("median_ms", 0.0)
                           for e in doc["effects"].values()])
        ax.bar(names, values, bottom=bottom, label=pname, color=colours(i % 20))
        bottom += values
    for x, total in enumerate(bottom):
        ax.annotate(f"{total:.1f}", (x, total), ha="center", va="bottom", fontsize=8)
    w, h = doc["size"]
    ax.set_ylabel("GPU time per frame, ms (median per pass)")
    ax.set_title(f"{os.path.basename(doc['scene'])} {w}x{h} - {doc['device']}\n"
                 f"timer: {doc['timer']}", fontsize=9)
    ax.legend(fontsize=8, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    plt.setp(ax.get_xticklabels(), rotation=20, ha="right", fontsize=8)
    fig.tight_layout()
    with atomic_path(path, batch=batch) as tmp:
        fig.savefig(tmp, format="png")
    plt.close(fig)


def write_outputs(result: ProfileRun, args: Any) -> None:
    """Print the tables and write the files the options ask for."""
    doc = summarise(result)
    print_report(doc)
    warning = honesty_warning(doc)
    if warning:
        say(f"kurv profile: {warning}", stderr=True)
    texts = {}
    if args.json:
        texts[args.json] = json.dumps(doc, indent=2) + "\n"
    if args.csv:
        texts[args.csv] = csv_text(result)
    if args.trace:
        texts[args.trace] = json.dumps(trace_events(result)) + "\n"
    with OutputBatch() as batch:  # every output in place, or none (an error, Ctrl-C)
        for path, text in texts.items():
            write_text(path, text, batch=batch)
        if args.plot:
            plot_png(doc, args.plot, batch)
    for path in [*texts, *([args.plot] if args.plot else [])]:
        say(f"wrote {path}")
