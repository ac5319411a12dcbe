"""What the profiler records: per-pass samples, per-frame samples and rolling statistics.

`FrameSample` and `PassSample` are the raw records (``Profiler.samples``), with times in
milliseconds on the profiler's clock (``time.perf_counter``); `PassTiming` is the summary the
demo's panel shows (``Profiler.rolling()``).
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property


@dataclass(frozen=True)
class PassSample:
    """One pass in one frame.

    Attributes:
        name: the pass name.
        gpu_ms: GPU time of the pass, in ms (wall time between fences in fenced mode).
        cpu_ms: Python time inside the pass's scope (binding, uniforms, draw calls), in ms.
        cpu_start_ms: when the scope began, on the profiler's clock (perf_counter, ms).
        gpu_start_ms: when the GPU began the pass, on the same clock; None in elapsed mode.
    """

    name: str
    gpu_ms: float
    cpu_ms: float
    cpu_start_ms: float
    gpu_start_ms: float | None


@dataclass(frozen=True)
class FrameSample:
    """One profiled frame: its passes in execution order.

    Attributes:
        index: the frame's number (counting every `begin_frame`, timed or not).
        cpu_start_ms: when `begin_frame` was called, on the profiler's clock (ms).
        cpu_ms: Python time from `begin_frame` to `end_frame`, in ms (the executor and passes).
        passes: the passes' samples.
    """

    index: int
    cpu_start_ms: float
    cpu_ms: float
    passes: tuple[PassSample, ...]

    @cached_property
    def gpu_ms(self) -> float:
        """The frame's GPU time: the sum of its passes', in ms."""
        return sum(p.gpu_ms for p in self.passes)

    @cached_property
    def by_name(self) -> dict[str, float]:
        """GPU ms per pass name (passes sharing a name are added)."""
        out: dict[str, float] = {}
        for p in self.passes:
            out[p.name] = out.get(p.name, 0.0) + p.gpu_ms
        return out

    def pass_ms(self, name: str) -> float:
        """GPU ms of the passes called `name` in this frame (0 if it did not run)."""
        return self.by_name.get(name, 0.0)


@dataclass(frozen=True)
class PassTiming:
    """Rolling statistics of one pass (or of the frame) over recent frames, in ms."""

    gpu_ms: float
    cpu_ms: float
    gpu_p95_ms: float
    gpu_median_ms: float
    frames: int


def quantile(values: list[float], q: float) -> float:
    """The q-quantile with linear interpolation (numpy's default), of a non-empty list.

    Plain Python: for the demo's few dozen values per pass and frame it is ten times faster
    than a numpy call.
    """
    ordered = sorted(values)
    position = q * (len(ordered) - 1)
    lo = int(position)
    hi = min(lo + 1, len(ordered) - 1)
    return ordered[lo] + (ordered[hi] - ordered[lo]) * (position - lo)


def summarise_timings(gpu: list[float], cpu: list[float]) -> PassTiming:
    """Statistics of GPU and CPU times in ms (at least one of each)."""
    return PassTiming(sum(gpu) / len(gpu), sum(cpu) / len(cpu), quantile(gpu, 0.95),
                      quantile(gpu, 0.5), len(gpu))
