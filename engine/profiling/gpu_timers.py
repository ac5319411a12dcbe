"""The three ways the profiler times a pass on the GPU: elapsed, timestamp and fenced.

Each timer brackets a pass with `start()` and `stop(mark)` and later turns the marks of a frame
into (start, duration) pairs in milliseconds on the profiler's clock (`time.perf_counter`, in
ms). Query timers never wait: `ready(marks)` says whether every result can be read now, and the
profiler reads a frame only then (a few frames later); `read(marks, wait=True)` is for tools
that drain the queue at the end of a run.

* `ElapsedTimer`: a GL_TIME_ELAPSED query around each pass, the usual GPU method. On Mesa
  llvmpipe it measures only the last tile of each rasteriser thread (about 1/100 of the work),
  and the first query of a context returns garbage, so one throw-away query is issued first.
* `TimestampTimer`: glQueryCounter(GL_TIMESTAMP) then glFlush before and after each pass. The
  flushes make each pass its own submission (its own llvmpipe "scene"), so the counters mark real
  completion; the begin counter excludes the idle time before the pass.
* `FencedTimer`: ctx.finish() before and after each pass and the wall clock: always available,
  slowest (it drains the pipeline twice per pass), the fallback and the cross-check.

docs/performance.md ("Timer queries on llvmpipe, measured") has the measurements behind this.
"""

from __future__ import annotations

import time
from typing import Any

from kurv.engine.profiling.gl_queries import TimerQueries

Timing = tuple[float | None, float]  # (start in ms on the profiler's clock, or None; ms)


def clock_ms() -> float:
    """The profiler's clock: time.perf_counter in milliseconds."""
    return time.perf_counter() * 1e3


class FencedTimer:
    """Wall-clock time between two ctx.finish() fences around each pass.

    Args:
        ctx: the moderngl context (anything with ``finish()``).
    """

    mode = "fenced"

    def __init__(self, ctx: Any):
        self._ctx = ctx

    def start(self) -> float:
        """Drain the pipeline, then note the time."""
        self._ctx.finish()
        return clock_ms()

    def stop(self, mark: float) -> Timing:
        """Drain the pipeline again: the pass's work is done."""
        self._ctx.finish()
        return mark, clock_ms() - mark

    def ready(self, marks: list[Timing]) -> bool:
        """Always: the times are known at `stop`."""
        return True

    def read(self, marks: list[Timing], wait: bool = False) -> list[Timing]:
        """The (start, duration) of each pass."""
        return list(marks)

    def discard(self, marks: list[Timing]) -> None:
        """Nothing to recycle."""

    def close(self) -> None:
        """Nothing to release."""


class _QueryTimer:
    """Shared by the query timers: a free list of query objects, recycled after reading.

    Args:
        queries: the context's timer-query calls.
    """

    mode = ""
    BATCH = 32

    def __init__(self, queries: TimerQueries):
        self.queries = queries
        self._free: list[int] = []
        self._all: list[int] = []

    def _take(self) -> int:
        if not self._free:
            new = self.queries.generate(self.BATCH)
            self._all.extend(new)
            self._free.extend(reversed(new))
        return self._free.pop()

    def _ids(self, marks: list[Any]) -> list[int]:
        raise NotImplementedError

    def ready(self, marks: list[Any]) -> bool:
        """Whether every result of these marks can be read without waiting."""
        ids = self._ids(marks)
        # Queries complete in submission order: test the last one first.
        return not ids or (self.queries.available(ids[-1])
                           and all(self.queries.available(q) for q in ids[:-1]))

    def read(self, marks: list[Any], wait: bool = False) -> list[Timing]:
        """(start, duration) per pass on the profiler's clock; recycles the queries.

        With `wait` False the results must be ready (`ready`); with True, reading waits.
        """
        if not wait and not self.ready(marks):
            raise RuntimeError("query results are not available yet")
        out = [self._timing(mark) for mark in marks]
        self.discard(marks)
        return out

    def _timing(self, mark: Any) -> Timing:
        raise NotImplementedError

    def discard(self, marks: list[Any]) -> None:
        """Give the marks' query objects back without reading them."""
        self._free.extend(self._ids(marks))

    def close(self) -> None:
        """Delete every query object this timer made."""
        self.queries.delete(self._all)
        self._all, self._free = [], []

    @property
    def query_count(self) -> int:
        """Query objects made so far (bounded by the frames in flight times the passes)."""
        return len(self._all)


class ElapsedTimer(_QueryTimer):
    """One GL_TIME_ELAPSED query per pass (its results have no start time)."""

    mode = "elapsed"

    def __init__(self, queries: TimerQueries):
        super().__init__(queries)
        # The first TIME_ELAPSED query of a context can return garbage (llvmpipe reports the
        # uptime): spend it on nothing.
        first = self._take()
        queries.begin_elapsed(first)
        queries.end_elapsed()
        self._free.insert(0, first)

    def start(self) -> int:
        """Begin a query (TIME_ELAPSED queries cannot nest: the profiler's scopes do not)."""
        query = self._take()
        self.queries.begin_elapsed(query)
        return query

    def stop(self, mark: int) -> int:
        """End the query."""
        self.queries.end_elapsed()
        return mark

    def _ids(self, marks: list[int]) -> list[int]:
        return list(marks)

    def _timing(self, mark: int) -> Timing:
        return None, self.queries.result(mark) * 1e-6


class TimestampTimer(_QueryTimer):
    """glQueryCounter(GL_TIMESTAMP) + glFlush before and after each pass."""

    mode = "timestamp"

    def __init__(self, queries: TimerQueries):
        super().__init__(queries)
        self._offset_ms = self._clock_offset()

    def _clock_offset(self) -> float:
        """GL clock minus the profiler's clock, in ms (GL timestamps -> trace times)."""
        best = (float("inf"), 0.0)  # (read duration, offset): keep the tightest of 5 reads
        for _ in range(5):
            before = clock_ms()
            gl = self.queries.now() * 1e-6
            after = clock_ms()
            if after - before < best[0]:
                best = (after - before, gl - (before + after) / 2)
        return best[1]

    def _mark(self) -> int:
        query = self._take()
        self.queries.timestamp(query)
        self.queries.flush()
        return query

    def start(self) -> int:
        """A timestamp when everything submitted before the pass has completed."""
        return self._mark()

    def stop(self, mark: int) -> tuple[int, int]:
        """A timestamp when the pass has completed."""
        return mark, self._mark()

    def _ids(self, marks: list[tuple[int, int]]) -> list[int]:
        return [q for pair in marks for q in pair]

    def _timing(self, mark: tuple[int, int]) -> Timing:
        t0, t1 = (self.queries.result(q) for q in mark)
        return t0 * 1e-6 - self._offset_ms, (t1 - t0) * 1e-6
