"""The profiler section of the demo's panel: a table of per-pass times and a rolling plot.

It reads the profiler through the interface of engine/profiling/profiler.py (``mode``,
``rolling()`` with ``gpu_ms``, ``cpu_ms`` and ``gpu_p95_ms`` per pass, ``history()`` per pass plus
``"frame"``) and falls back gracefully where a profiler lacks part of it (`NullProfiler` has only
the mode): the table then says there are no timings, and the plot shows the window's frame times.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from imgui_bundle import imgui, implot

# What each timer mode measures, shown next to its name.
MODE_NOTES = {
    "elapsed": "GL_TIME_ELAPSED queries",
    "timestamp": "GL_TIMESTAMP + flush per pass",
    "fenced": "CPU clock, ctx.finish() after each pass",
    "off": "not timing passes",
}
PLOT_HEIGHT = 190


def timer_mode(profiler: Any) -> str:
    """The profiler's timer mode, e.g. ``timestamp``; ``off`` when it does not say."""
    return str(getattr(profiler, "mode", "off"))


def pass_timings(profiler: Any) -> dict[str, Any]:
    """Rolling per-pass timings by pass name of the passes the latest timed frame ran, or {}
    when the profiler has none: a pass that stopped running (the effect was switched) leaves
    the table and its sum at once, though its rolling window still holds it."""
    rolling = getattr(profiler, "rolling", None)
    if not callable(rolling):
        return {}
    timings = dict(rolling())
    running = current_passes(profiler)
    return timings if running is None else {n: t for n, t in timings.items() if n in running}


def current_passes(profiler: Any) -> set[str] | None:
    """The passes of the latest timed frame (None when the profiler keeps no samples)."""
    samples = getattr(profiler, "samples", None)
    if not samples:
        return None
    return {p.name for p in samples[-1].passes}


def time_series(profiler: Any, frame_ms: Sequence[float]) -> dict[str, np.ndarray]:
    """Series to plot: the profiler's history (ms), with `frame_ms` as "frame" if it has none."""
    history = getattr(profiler, "history", None)
    series = dict(history()) if callable(history) else {}
    if not series.get("frame"):
        series["frame"] = list(frame_ms)
    return {name: np.asarray(values, dtype=np.float64) for name, values in series.items()
            if len(values)}


def timer_description(profiler: Any) -> str:
    """What the timer measures: the profiler's own words (``describe()``) or the mode's note."""
    describe = getattr(profiler, "describe", None)
    text = describe() if callable(describe) else ""
    mode = timer_mode(profiler)
    return text if text and text != mode else MODE_NOTES.get(mode, "unknown mode")


def draw_profiler(profiler: Any, frame_ms: Sequence[float]) -> None:
    """Draw the timer mode, the per-pass table and the rolling plot.

    The table is the plot's legend: each pass name is written in its line's colour.
    """
    imgui.text(f"timer: {timer_mode(profiler)}")
    imgui.push_text_wrap_pos(0.0)
    imgui.text_disabled(timer_description(profiler))
    imgui.pop_text_wrap_pos()
    if frame_ms:
        ms = float(np.mean(frame_ms[-30:]))
        imgui.text(f"window frame: {ms:.1f} ms ({1000.0 / ms if ms > 0 else 0:.0f} fps)")
    series = time_series(profiler, frame_ms)
    colours = {name: implot.get_colormap_color(i % implot.get_colormap_size())
               for i, name in enumerate(series)}
    running = current_passes(profiler)
    stopped = set() if running is None else {n for n in series if n != "frame"} - running
    timings = pass_timings(profiler)
    if timings:
        frame = getattr(profiler, "frame_timing", None)
        _draw_table(timings, frame() if callable(frame) else None, colours)
    else:
        imgui.text_disabled("no per-pass timings from this profiler")
    if series and implot.begin_plot("##timings", imgui.ImVec2(-1, PLOT_HEIGHT),
                                    implot.Flags_.no_legend):
        fit = implot.AxisFlags_.auto_fit
        implot.setup_axes("", "ms", fit | implot.AxisFlags_.no_tick_labels, fit)
        for name, values in series.items():  # a stopped pass: its history, faint and thin
            colour = colours[name]
            if name in stopped:
                colour = imgui.ImVec4(colour.x, colour.y, colour.z, 0.3)
            implot.plot_line(name, values, spec=implot.Spec(line_color=colour,
                                                            line_weight=0.5 if name in stopped
                                                            else 1.0))
        implot.end_plot()
    if "frame" in series and not timings:
        imgui.text_colored(colours["frame"], "frame")


def _draw_table(timings: dict[str, Any], frame: Any, colours: dict[str, Any]) -> None:
    flags = (imgui.TableFlags_.borders_inner_v | imgui.TableFlags_.row_bg
             | imgui.TableFlags_.sizing_stretch_prop)
    if not imgui.begin_table("passes", 4, flags):
        return
    for title in ("pass", "GPU ms", "CPU ms", "GPU p95"):
        imgui.table_setup_column(title)
    imgui.table_headers_row()
    totals = {"gpu_ms": 0.0, "cpu_ms": 0.0}
    for name, timing in timings.items():
        if name == "frame":
            continue
        _row(name, timing, colours.get(name))
        for key in totals:
            totals[key] += getattr(timing, key, None) or 0.0
    _row("sum", totals, None)
    if frame is not None:  # GPU: sum of the passes; CPU: the whole frame, Python included
        _row("frame", frame, colours.get("frame"))
    imgui.end_table()


def _row(name: str, timing: Any, colour: Any) -> None:
    imgui.table_next_row()
    imgui.table_next_column()
    if colour is None:
        imgui.text_disabled(name)
    else:
        imgui.text_colored(colour, name)
    for key in ("gpu_ms", "cpu_ms", "gpu_p95_ms"):
        imgui.table_next_column()
        value = timing.get(key) if isinstance(timing, dict) else getattr(timing, key, None)
        imgui.text("-" if value is None else f"{value:.2f}")
