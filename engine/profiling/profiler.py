"""The per-pass profiler the graph executor wraps around every pass.

`RenderGraph.execute` calls ``profiler.scope(pass_name)`` around each live pass and the renderer
calls `begin_frame()` and `end_frame()` around the graph, so passes hold no timing code. For each
pass the profiler records the GPU time (by one of the timers of engine/profiling/gpu_timers.py) and
the CPU time (Python, inside the scope), and keeps:

* `samples`: raw per-frame records (`FrameSample`), for the tools (``kurv profile``);
* `rolling()`: per-pass means and 95th percentiles over the last `window` frames, for the demo;
* `history()`: the last frames' GPU milliseconds per pass, aligned, for plots.

GPU results are read a few frames late and only when ready: `end_frame()` never waits. At most
`max_frames_in_flight` frames wait for results; a frame begun while that many are pending is not
timed (it is counted in `dropped_frames`) rather than stalling the pipeline. Tools that want every
frame call `resolve(max_pending)`, which does wait.

`create_profiler(ctx, "auto")` calibrates the timer first (engine/profiling/timer_calibration.py):
it times a known draw with each method and keeps the first that agrees with the finish-fenced wall
time, so the numbers measure real work on this driver, and `describe()` says which mode made them.
"""

from __future__ import annotations

import contextlib
import time
from collections import deque
from collections.abc import Iterator
from dataclasses import dataclass, field
from typing import Any

from kurv.engine.errors import KurvError
from kurv.engine.profiling.gl_queries import TimerQueries
from kurv.engine.profiling.gpu_timers import ElapsedTimer, FencedTimer, TimestampTimer
from kurv.engine.profiling.samples import FrameSample, PassSample, PassTiming, summarise_timings
from kurv.engine.profiling.timer_calibration import Calibration, calibrate
from kurv.engine.render.graph import NullProfiler

MODES = ("auto", "elapsed", "timestamp", "fenced", "off")


@dataclass
class _OpenFrame:
    index: int
    cpu_start_ms: float
    timed: bool
    records: list[tuple[str, float, float, Any]] = field(default_factory=list)
    cpu_ms: float = 0.0


class Profiler:
    """Times every pass of every frame with one GPU timer, plus the CPU time beside it.

    Args:
        timer: an `ElapsedTimer`, `TimestampTimer` or `FencedTimer`
        (engine/profiling/gpu_timers.py). window: frames in the rolling statistics (`rolling()`).
        history_frames: frames in `history()`. keep_frames: frames kept in `samples` (None: all, for
        tools that profile a fixed run). max_frames_in_flight: frames whose GPU results may be
        pending at once. calibration: how auto mode chose the timer, if it did.
    """

    def __init__(self, timer: Any, *, window: int = 60, history_frames: int = 300,
                 keep_frames: int | None = 1000, max_frames_in_flight: int = 4,
                 calibration: Calibration | None = None):
        self.timer = timer
        self.window = window
        self.history_frames = history_frames
        self.max_frames_in_flight = max_frames_in_flight
        self.calibration = calibration
        if keep_frames is not None:
            keep_frames = max(keep_frames, window, history_frames)
        self.samples: deque[FrameSample] = deque(maxlen=keep_frames)
        self.dropped_frames = 0
        self._pending: deque[_OpenFrame] = deque()
        self._open: _OpenFrame | None = None
        self._in_scope = False
        self._frames = 0
        self._rolling: tuple[int, dict[str, PassTiming]] | None = None
        self._history: tuple[int, dict[str, list[float]]] | None = None
        self._stored = 0

    @property
    def mode(self) -> str:
        """The timer: "elapsed", "timestamp" or "fenced"."""
        return self.timer.mode

    @property
    def pending_frames(self) -> int:
        """Frames whose GPU results have not been read yet."""
        return len(self._pending)

    def describe(self) -> str:
        """The mode, and for auto mode why it was chosen."""
        return self.calibration.describe() if self.calibration else self.mode

    # -- the executor's hooks ------------------------------------------------------------------

    def begin_frame(self) -> None:
        """Start a frame. A frame left open (its graph raised) is dropped."""
        if self._open is not None:
            self._drop(self._open)
        self._collect(wait=False)
        timed = len(self._pending) < self.max_frames_in_flight
        self._open = _OpenFrame(self._frames, time.perf_counter() * 1e3, timed)
        self._frames += 1

    @contextlib.contextmanager
    def scope(self, name: str) -> Iterator[None]:
        """Time one pass. Scopes are flat: one pass at a time, inside a frame."""
        frame = self._open
        if frame is None:
            raise RuntimeError(f"profiler scope '{name}' outside a frame: call begin_frame() "
                               "first (Renderer.render does)")
        if self._in_scope:
            raise RuntimeError(f"profiler scope '{name}' inside another scope: scopes do not nest")
        self._in_scope = True
        mark = self.timer.start() if frame.timed else None
        t0 = time.perf_counter()
        try:
            yield
        finally:
            t1 = time.perf_counter()
            if frame.timed:
                mark = self.timer.stop(mark)
            self._in_scope = False
            frame.records.append((name, t0 * 1e3, (t1 - t0) * 1e3, mark))

    def end_frame(self) -> None:
        """End the frame and read whatever earlier frames have ready (never waits)."""
        frame, self._open = self._open, None
        if frame is None:
            return
        frame.cpu_ms = time.perf_counter() * 1e3 - frame.cpu_start_ms
        if frame.timed:
            self._pending.append(frame)
        else:
            self.dropped_frames += 1
        self._collect(wait=False)

    # -- results -------------------------------------------------------------------------------

    def resolve(self, max_pending: int = 0) -> None:
        """Wait for GPU results until at most `max_pending` frames are unread (tools only)."""
        while len(self._pending) > max_pending:
            self._read(self._pending.popleft(), wait=True)

    def rolling(self) -> dict[str, PassTiming]:
        """Per pass, GPU and CPU means and the GPU 95th percentile over the last frames."""
        if self._rolling is not None and self._rolling[0] == self._stored:
            return self._rolling[1]
        gpu: dict[str, list[float]] = {}
        cpu: dict[str, list[float]] = {}
        for frame in self._recent(self.window):
            for p in frame.passes:
                gpu.setdefault(p.name, []).append(p.gpu_ms)
                cpu.setdefault(p.name, []).append(p.cpu_ms)
        stats = {name: summarise_timings(gpu[name], cpu[name]) for name in gpu}
        self._rolling = (self._stored, stats)
        return stats

    def frame_timing(self) -> PassTiming | None:
        """Rolling statistics of whole frames (GPU: sum of passes; CPU: begin to end)."""
        frames = self._recent(self.window)
        if not frames:
            return None
        return summarise_timings([f.gpu_ms for f in frames], [f.cpu_ms for f in frames])

    def history(self) -> dict[str, list[float]]:
        """The last frames' GPU ms per pass (0 where a pass did not run), and "frame"."""
        if self._history is not None and self._history[0] == self._stored:
            return self._history[1]
        frames = self._recent(self.history_frames)
        names = dict.fromkeys(name for f in frames for name in f.by_name)
        out = {name: [f.by_name.get(name, 0.0) for f in frames] for name in names}
        if frames:
            out["frame"] = [f.gpu_ms for f in frames]
        self._history = (self._stored, out)
        return out

    def clear(self) -> None:
        """Forget all samples and pending frames (after a warm-up, or on the demo's reset)."""
        while self._pending:
            self._drop(self._pending.popleft())
        self.samples.clear()
        self.dropped_frames = 0
        self._stored += 1

    def close(self) -> None:
        """Release the timer's GL objects."""
        self.clear()
        self.timer.close()

    # -- internals -----------------------------------------------------------------------------

    def _recent(self, count: int) -> list[FrameSample]:
        n = len(self.samples)
        return [self.samples[i] for i in range(max(0, n - count), n)]

    def _collect(self, wait: bool) -> None:
        while self._pending:
            frame = self._pending[0]
            if not wait and not self.timer.ready([r[3] for r in frame.records]):
                return
            self._read(self._pending.popleft(), wait=True)

    def _read(self, frame: _OpenFrame, wait: bool) -> None:
        timings = self.timer.read([r[3] for r in frame.records], wait=wait)
        passes = tuple(
            PassSample(name, gpu_ms, cpu_ms, cpu_start, gpu_start)
            for (name, cpu_start, cpu_ms, _), (gpu_start, gpu_ms) in zip(frame.records, timings,
                                                                          strict=True)
        )
        self.samples.append(FrameSample(frame.index, frame.cpu_start_ms, frame.cpu_ms, passes))
        self._stored += 1

    def _drop(self, frame: _OpenFrame) -> None:
        if frame.timed:
            self.timer.discard([r[3] for r in frame.records if r[3] is not None])


def create_profiler(ctx: Any, mode: str = "auto", **options: Any) -> Profiler | NullProfiler:
    """A profiler for `ctx` with the given timer mode.

    Args:
        ctx: the moderngl context the passes draw with.
        mode: "auto" (calibrate and choose), "elapsed", "timestamp", "fenced" or "off".
        **options: passed to `Profiler` (window, history_frames, keep_frames, ...).

    Raises:
        KurvError: for an unknown mode, or a query mode the driver does not support.
    """
    if mode not in MODES:
        raise KurvError(f"unknown timer mode '{mode}' (known: {', '.join(MODES)})")
    if mode == "off":
        return NullProfiler()
    if mode == "fenced":
        return Profiler(FencedTimer(ctx), **options)
    queries = TimerQueries.load(ctx)
    if queries is None:
        if mode == "auto":
            return Profiler(FencedTimer(ctx), calibration=Calibration.unavailable(), **options)
        raise KurvError(f"timer mode '{mode}' needs GL timer queries, which this driver lacks "
                        "(use 'fenced')")
    if mode == "auto":
        calibration = calibrate(ctx, queries)
        mode = calibration.mode
        options["calibration"] = calibration
    timers = {"elapsed": ElapsedTimer, "timestamp": TimestampTimer}
    timer = timers[mode](queries) if mode in timers else FencedTimer(ctx)
    return Profiler(timer, **options)
