"""The per-pass profiler: what it reports, that it never waits, and that it measures real work."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from kurv.engine.profiling.gpu_timers import ElapsedTimer, FencedTimer, TimestampTimer
from kurv.engine.profiling.profiler import Profiler, create_profiler
from kurv.engine.render.graph import NullProfiler, RenderGraph
from kurv.engine.render.resources import release_framebuffer

SIZE = (256, 192)
# Loop iterations of the workload passes: "double" has twice the fragment work of "single".
SINGLE = 96
FRAMES = 15  # per profiler; the medians must hold while other processes share the cores


class FakeQueries:
    """Timer queries whose results arrive only when the test says so (`complete`)."""

    def __init__(self):
        self._ids = itertools.count(1)
        self.results: dict[int, int] = {}
        self.issued: list[int] = []
        self.active: int | None = None
        self.reads = 0

    def generate(self, count):
        return [next(self._ids) for _ in range(count)]

    def delete(self, ids):
        pass

    def begin_elapsed(self, query):
        assert self.active is None, "TIME_ELAPSED queries nested"
        self.active = query
        self._issue(query)

    def end_elapsed(self):
        assert self.active is not None
        self.active = None

    def timestamp(self, query):
        self._issue(query)

    def flush(self):
        pass

    def now(self):
        return 0

    def _issue(self, query):
        self.results.pop(query, None)  # a recycled query has no result until it completes again
        self.issued.append(query)

    def available(self, query):
        return query in self.results

    def result(self, query):
        if query not in self.results:
            raise AssertionError(f"blocked on unfinished query {query}")
        self.reads += 1
        return self.results[query]

    def complete(self, values):
        """Give every issued, unfinished query its next value from `values` (ns)."""
        for query in self.issued:
            if query not in self.results:
                self.results[query] = next(values)


def _frame(profiler, names):
    profiler.begin_frame()
    for name in names:
        with profiler.scope(name):
            pass
    profiler.end_frame()


def test_never_blocks_on_an_unfinished_query():
    queries = FakeQueries()
    timer = ElapsedTimer(queries)
    profiler = Profiler(timer, max_frames_in_flight=3)
    for _ in range(5):
        _frame(profiler, ["gbuffer", "ssao", "composite"])
    assert queries.reads == 0 and not profiler.samples
    assert profiler.pending_frames == 3 and profiler.dropped_frames == 2
    assert timer.query_count == timer.BATCH  # bounded: no query per frame beyond the ring

    queries.complete(itertools.count(1_000_000, 1_000_000))  # 1 ms, 2 ms, ... in issue order
    _frame(profiler, ["gbuffer", "ssao", "composite"])  # reads the three ready frames
    assert [f.index for f in profiler.samples] == [0, 1, 2]
    # Issue order: the throw-away first query (1 ms), then three passes per frame.
    assert [p.gpu_ms for p in profiler.samples[0].passes] == pytest.approx([2.0, 3.0, 4.0])
    assert profiler.samples[2].gpu_ms == pytest.approx(8 + 9 + 10)
    assert profiler.pending_frames == 1  # the newest frame's queries are still unfinished
    with pytest.raises(AssertionError):
        profiler.resolve()  # the tools' explicit wait does read (here: the fake refuses)


def test_timestamp_mode_times_each_pass_between_its_counters():
    queries = FakeQueries()
    profiler = Profiler(TimestampTimer(queries))
    _frame(profiler, ["a", "b"])
    # a: 10 -> 13 ms, b: 14 -> 20 ms (the gap 13 -> 14 is idle time, not b's).
    queries.complete(iter(int(t * 1e6) for t in (10, 13, 14, 20)))
    profiler.resolve()
    a, b = profiler.samples[0].passes
    assert (a.gpu_ms, b.gpu_ms) == pytest.approx((3.0, 6.0))
    assert b.gpu_start_ms - a.gpu_start_ms == pytest.approx(4.0)


def test_rolling_statistics_and_history_are_exact():
    queries = FakeQueries()
    profiler = Profiler(ElapsedTimer(queries), window=60, history_frames=10)
    ms = iter(range(1, 10_000))
    queries.complete(iter([0]))  # the throw-away first query
    for k in range(100):
        names = ["gbuffer", "ssao"] if k % 2 else ["gbuffer"]
        _frame(profiler, names)
        queries.complete(iter(int(next(ms) * 1e6) for _ in names))
    profiler.resolve()
    frames = list(profiler.samples)[-60:]
    gbuffer = [f.pass_ms("gbuffer") for f in frames]
    stats = profiler.rolling()
    assert stats["gbuffer"].gpu_ms == pytest.approx(np.mean(gbuffer))
    assert stats["gbuffer"].gpu_p95_ms == pytest.approx(np.percentile(gbuffer, 95))
    assert stats["gbuffer"].frames == 60 and stats["ssao"].frames == 30
    assert stats["ssao"].gpu_median_ms == pytest.approx(
        np.median([f.pass_ms("ssao") for f in frames if f.by_name.get("ssao")]))
    totals = [f.gpu_ms for f in frames]
    whole = profiler.frame_timing()
    assert whole.gpu_ms == pytest.approx(np.mean(totals))
    assert whole.gpu_p95_ms == pytest.approx(np.percentile(totals, 95))
    history = profiler.history()
    assert list(history) == ["gbuffer", "ssao", "frame"]
    assert all(len(v) == 10 for v in history.values())
    assert history["ssao"][0::2] == [0.0] * 5  # aligned: 0 where the pass did not run
    assert history["frame"] == pytest.approx(np.add(history["gbuffer"], history["ssao"]))


def test_scopes_need_a_frame_and_do_not_nest():
    profiler = Profiler(FencedTimer(_NoGL()))
    with pytest.raises(RuntimeError, match="outside a frame"):
        with profiler.scope("a"):
            pass
    profiler.begin_frame()
    with pytest.raises(RuntimeError, match="do not nest"):
        with profiler.scope("a"), profiler.scope("b"):
            pass


def test_null_profiler_reports_nothing():
    null = NullProfiler()
    assert null.mode == "off" and null.rolling() == {} and null.history() == {}
    assert null.frame_timing() is None and not null.samples


class _NoGL:
    def finish(self):
        pass


# -- on the GL context: real passes of known cost ---------------------------------------------


def _workload_graph(rc, target):
    from kurv.engine.profiling.workload import add_workload_pass

    graph = RenderGraph(SIZE)
    graph.import_target("screen", target, SIZE)
    single = add_workload_pass(graph, rc, "single", SINGLE)
    double = add_workload_pass(graph, rc, "double", 2 * SINGLE, source=single)
    add_workload_pass(graph, rc, "unused", SINGLE)  # nobody reads it: culled
    add_workload_pass(graph, rc, "final", SINGLE // 4, output="screen", desc=None, source=double)
    return graph


class _Bench:
    """Auto-mode and fenced profilers timing the workload graph, frame by frame in turn."""

    def __init__(self, ctx):
        from kurv.engine.render.context import RenderContext
        from kurv.engine.render.resources import GLAllocator, TexturePool

        self.ctx = ctx
        self.rc = RenderContext(ctx)
        self.pool = TexturePool(GLAllocator(ctx))
        self.target = ctx.texture(SIZE, 4)
        self.fbo = ctx.framebuffer(color_attachments=[self.target])
        self.auto = create_profiler(ctx, "auto")
        self.fenced = create_profiler(ctx, "fenced")
        for _ in range(2):  # warm-up: shader JIT
            _workload_graph(self.rc, self.fbo).execute(ctx, self.pool)

    def run(self, frames=FRAMES):
        """Time `frames` frames with each profiler, in turn (their samples start afresh)."""
        for profiler in (self.auto, self.fenced):
            profiler.clear()
        for _ in range(frames):
            for profiler in (self.auto, self.fenced):
                profiler.begin_frame()
                _workload_graph(self.rc, self.fbo).execute(self.ctx, self.pool, profiler)
                profiler.end_frame()
        self.auto.resolve()
        return self.auto, self.fenced

    def close(self):
        self.auto.close()
        self.pool.clear()
        release_framebuffer(self.ctx, self.fbo)  # it is bound: a plain release breaks the next
        self.target.release()


@pytest.fixture(scope="module")
def bench(gl_context):
    with gl_context:  # module fixtures run before the per-test fixture makes it current
        bench = _Bench(gl_context)
    yield bench
    with gl_context:
        bench.close()


@pytest.fixture(scope="module")
def timed(bench, gl_context):
    """One run of interleaved frames: (auto profiler, fenced profiler)."""
    with gl_context:
        return bench.run()


def _medians(profiler):
    return {name: t.gpu_median_ms for name, t in profiler.rolling().items()}


def test_reports_every_live_pass_and_skips_culled_ones(timed, gl):
    for profiler in timed:
        assert list(profiler.rolling()) == ["single", "double", "final"]
        assert all([p.name for p in f.passes] == ["single", "double", "final"]
                   for f in profiler.samples)
        assert len(profiler.samples) == FRAMES and profiler.dropped_frames == 0


def _paired_ratios(auto, fenced, name):
    # Frames k of both profilers ran back to back: their ratio cancels slow load changes.
    return [a.pass_ms(name) / f.pass_ms(name)
            for a, f in zip(auto.samples, fenced.samples, strict=True)]


@pytest.mark.slow
def test_auto_mode_measures_real_work(bench, timed, gl):
    auto, fenced = timed
    if "llvmpipe" in gl.info["GL_RENDERER"]:
        assert auto.mode != "elapsed"  # TIME_ELAPSED reads a fraction of the work there
    assert auto.calibration is not None and auto.mode in auto.describe()
    # Other processes on a shared 2-core machine can disturb most frames of a run (they steal
    # the rasteriser's cores at random); a run that disagrees is measured again, twice at most.
    # A timer that does not measure the work (elapsed on llvmpipe reads 5-60%) fails every run.
    medians = []
    for attempt in range(3):
        if attempt:
            auto, fenced = bench.run()
        medians.append([float(np.median(_paired_ratios(auto, fenced, name)))
                        for name in ("single", "double")])
        if all(abs(m - 1) <= 0.10 for m in medians[-1]):
            break
    assert all(abs(m - 1) <= 0.10 for m in medians[-1]), (auto.describe(), medians)


def test_twice_the_fragment_work_takes_about_twice_the_time(timed, gl):
    _, fenced = timed
    m = _medians(fenced)
    assert 1.5 < m["double"] / m["single"] < 2.5, m


def test_gpu_times_follow_the_frame_order(timed, gl):
    auto, _ = timed
    for frame in auto.samples:
        starts = [p.gpu_start_ms for p in frame.passes]
        if None in starts:  # elapsed queries have no start time
            continue
        ends = [s + p.gpu_ms for s, p in zip(starts, frame.passes, strict=True)]
        assert all(e <= s + 0.05 for e, s in zip(ends, starts[1:], strict=False))
        assert all(p.cpu_ms >= 0 for p in frame.passes)
