"""Auto mode: find out which GPU timer measures real work on this driver.

`calibrate()` draws a known workload (engine/profiling/workload.py) into a small target, first
raising its iteration count until the finish-fenced wall time is a few milliseconds (so that fence
overhead is negligible), then times the same draw with each timer of engine/profiling/gpu_timers.py,
interleaved, and keeps the first mode, in the order elapsed, timestamp, whose time is within
`tolerance` of the fenced time. On real GPUs elapsed queries agree; on Mesa llvmpipe they report 1
to 20% of the work and timestamps with flushes agree; if neither does, the profiler falls back to
fenced.

Each mode's time is the minimum of several repeats: other processes on the machine only ever add
time (on a CPU rasteriser they compete for the cores), so the minimum is the stable estimate. A
failed comparison is retried (`attempts`) before fenced is chosen, for the same reason.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from kurv.engine.profiling.gpu_timers import ElapsedTimer, FencedTimer, TimestampTimer
from kurv.engine.profiling.workload import workload_program
from kurv.engine.render.shaders import ShaderLibrary

PREFERENCE = ("elapsed", "timestamp")  # cheapest first; fenced is the fallback
CALIBRATION_SIZE = (256, 256)
MAX_ITERATIONS = 1 << 20


@dataclass(frozen=True)
class Calibration:
    """The result of `calibrate()`.

    Attributes:
        mode: the chosen timer mode.
        fenced_ms: fenced wall time of the known draw (0 when nothing was measured), in ms.
        measured: time of the same draw per query mode, in ms.
        iterations: loop iterations per pixel of the known draw.
        tolerance: the accepted relative difference to the fenced time.
    """

    mode: str
    fenced_ms: float = 0.0
    measured: dict[str, float] = field(default_factory=dict)
    iterations: int = 0
    tolerance: float = 0.1

    @classmethod
    def unavailable(cls) -> Calibration:
        """The driver has no timer queries: fenced timing, nothing measured."""
        return cls("fenced")

    def ratio(self, mode: str) -> float:
        """`mode`'s time of the known draw over its fenced wall time."""
        return self.measured[mode] / self.fenced_ms

    def describe(self) -> str:
        """E.g. ``timestamp (auto: a 3.1 ms draw reads 0.04 ms elapsed, 3.1 ms timestamp)``."""
        if not self.measured:
            return f"{self.mode} (auto: this driver has no timer queries)"
        reads = ", ".join(f"{ms:.3g} ms {mode}" for mode, ms in self.measured.items())
        return f"{self.mode} (auto: a {self.fenced_ms:.3g} ms fenced draw reads {reads})"

    def as_dict(self) -> dict:
        """For JSON reports."""
        return {"mode": self.mode, "fenced_ms": self.fenced_ms, "measured_ms": self.measured,
                "iterations": self.iterations, "tolerance": self.tolerance}


def calibrate(ctx, queries, *, tolerance: float = 0.1, target_ms: float = 8.0,
              repeats: int = 7, attempts: int = 3) -> Calibration:
    """Time a known draw with every timer and choose the mode that agrees with fenced time.

    Args:
        ctx: the moderngl context.
        queries: its `TimerQueries`.
        tolerance: largest accepted relative difference between a query mode and fenced time.
        target_ms: the fenced duration the known draw is scaled to.
        repeats: timings per mode and attempt (their minimum is compared).
        attempts: comparisons made before falling back to fenced.
    """
    previous = ctx.fbo
    target = ctx.texture(CALIBRATION_SIZE, 4)
    fbo = ctx.framebuffer(color_attachments=[target])
    program = workload_program(ShaderLibrary(ctx))
    vao = ctx.vertex_array(program, [])
    timers: dict[str, FencedTimer | ElapsedTimer | TimestampTimer] = {
        "fenced": FencedTimer(ctx), "elapsed": ElapsedTimer(queries),
        "timestamp": TimestampTimer(queries)}

    def time_once(timer) -> float:
        ctx.finish()
        mark = timer.start()
        vao.render(vertices=3)
        mark = timer.stop(mark)
        ctx.finish()
        return timer.read([mark], wait=True)[0][1]

    try:
        fbo.use()
        iterations = 8
        program["u_iterations"] = iterations
        time_once(timers["fenced"])  # the first draw of a program may compile it (llvmpipe JIT)
        while iterations < MAX_ITERATIONS:
            program["u_iterations"] = iterations
            fenced = min(time_once(timers["fenced"]) for _ in range(2))
            if fenced >= target_ms:
                break
            iterations *= max(2, min(16, int(target_ms / max(fenced, 1e-3)) + 1))
        program["u_iterations"] = iterations = min(iterations, MAX_ITERATIONS)
        for _ in range(attempts):
            times: dict[str, list[float]] = {name: [] for name in timers}
            for _ in range(repeats):  # interleaved, so that slow drifts hit every mode alike
                for name, timer in timers.items():
                    times[name].append(time_once(timer))
            result = _choose({name: min(t) for name, t in times.items()}, iterations, tolerance)
            if result.mode != "fenced":
                break
    finally:
        # Rebind before releasing: moderngl rebinds its last framebuffer after creating one,
        # and a released one would leave GL_INVALID_OPERATION behind.
        (previous or ctx.detect_framebuffer(0)).use()
        ctx.fbo = previous
        for timer in timers.values():
            timer.close()
        for obj in (vao, program, fbo, target):
            obj.release()
    return result


def _choose(best: dict[str, float], iterations: int, tolerance: float) -> Calibration:
    fenced = best["fenced"]
    measured = {mode: best[mode] for mode in PREFERENCE}
    mode = next((m for m in PREFERENCE if abs(measured[m] / fenced - 1) <= tolerance), "fenced")
    return Calibration(mode, fenced, measured, iterations, tolerance)
