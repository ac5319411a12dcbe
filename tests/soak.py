"""What the soak tests measure, and the switching they script (tests/test_soak.py).

`Switcher` draws, from a seeded generator, the next frame's effect, view, parameters and size:
every numeric parameter of the chosen effect, the blur and the composite is drawn from its
declared range; parameters that may select a shader variant (ints with ``define=``, bools)
take one of the combinations the sweep runs (all at their defaults, or one of them at its other
value), so the number of programs is bounded; the first frames go through all of them, after
which it must not grow.

`Usage` samples what must stay bounded: the GL objects alive as the driver counts them
(tests/gl_objects.py), wrappers dropped without a release (the context's ``gc_mode =
"context_gc"`` queues their objects: each would be a leaked GL object), the resident memory of
the process and the texture pool.

Run as a script under a display, it soaks the demo the way ``kurv demo --frames N`` runs it:
``python tests/soak.py SCENE FRAMES SEED`` opens the demo's window (GLFW), renders FRAMES frames
switching every few and prints the samples as JSON.
"""

from __future__ import annotations

import gc
import json
import sys
from dataclasses import dataclass, field

import numpy as np

SIZES = ((64, 48), (96, 72), (80, 60), (50, 38), (128, 96), (72, 72))
SWITCH_EVERY = 4  # frames between switches
# Float parameters whose value, not only a uniform, picks the frame's passes: with baked_ao above
# 0 the G-buffer writes the surface target (effects/recipe.py). The soak sweeps both states (0
# and the value here) like a bool's and keeps the random phase to them.
PASS_SELECTING = {("composite", "baked_ao"): ("0", "0.5")}
WARM_UP = 200  # random frames after the variant sweep before the samples that count


def live_gl_objects(ctx) -> tuple[int, int]:
    """GL objects alive in `ctx` as the driver sees them (tests/gl_objects.py): (all kinds,
    programs)."""
    from gl_objects import count_gl_objects

    counts = count_gl_objects(ctx)
    return sum(counts.values()), counts["program"]


def leaked_gl_objects(ctx) -> int:
    """GL objects whose wrapper was dropped without a release (``gc_mode = "context_gc"``
    queues every dropped wrapper's object; released ones are queued as InvalidObject)."""
    return sum(1 for o in ctx.objects if type(o).__name__ != "InvalidObject")


def resident_mib() -> float:
    """Resident memory of this process, MiB."""
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    return 0.0


def pool_bound(offscreen, config, camera, pipeline) -> int:
    """The most textures the pool may hold while frames switch every `SWITCH_EVERY` frames
    (over `config`, from `camera`):
    the largest frame's transient textures (any effect, any view), twice (the pool keeps a
    texture idle for 3 frames, so the previous configuration's may still be there)."""
    from kurv.engine.config import SETTINGS
    from kurv.engine.params import Override

    most = 0
    for effect in Switcher(pipeline, 0).effects:
        for view in Switcher(pipeline, 0).views:
            frame = config.with_layer(Override.each(SETTINGS, {"effect": effect, "view": view}))
            graph = offscreen.renderer.declare(None, SIZES[0], camera, frame)
            most = max(most, len(graph.compile().descs))
    return 2 * most


@dataclass
class Usage:
    """Samples (frame, GL objects, leaked objects, resident MiB, pool textures, pool bytes,
    programs)."""

    samples: list[tuple[int, int, int, float, int, int, int]] = field(default_factory=list)

    def sample(self, frame: int, ctx, pool) -> None:
        gc.collect()
        objects, programs = live_gl_objects(ctx)
        self.samples.append((frame, objects, leaked_gl_objects(ctx), resident_mib(),
                             pool.texture_count, pool.allocated_bytes, programs))

    def column(self, i: int, after: int = 0) -> np.ndarray:
        return np.array([s[i] for s in self.samples if s[0] >= after])


class Switcher:
    """The scripted switching: `next(frame)` returns None or (effect, view, overrides, size).

    The first frames (`warm_up` of them) go once through every shader variant the switching
    can reach: each effect with each combination of its variant parameters' two values, the
    blur's, in every view, one frame each. After them no new program may appear, so the GL
    objects must stay flat while the rest switch at random every `SWITCH_EVERY` frames.
    """

    def __init__(self, pipeline, seed: int):
        from kurv.engine.params import specs

        self.rng = np.random.default_rng(seed)
        settings = {s.name: s for s in specs(pipeline.Settings)}
        self.effects = list(settings["effect"].choices)
        self.views = list(settings["view"].choices)
        self.specs = {name: specs(cls.Params) for name, cls in pipeline.effects.items()}
        self.combos = {effect: self._variants(effect) for effect in self.effects}
        self.plan = [(effect, view, overrides, SIZES[0]) for effect in self.effects
                     for overrides in self.combos[effect] for view in self.views]
        self.warm_up = WARM_UP + len(self.plan)

    @staticmethod
    def _two(s, owner: str = "") -> list[str]:
        """The two values a variant parameter takes: false and true, or its lowest two."""
        if (owner, s.name) in PASS_SELECTING:
            return list(PASS_SELECTING[owner, s.name])
        if s.kind is bool:
            return ["false", "true"]
        lo = s.lo if s.lo is not None else 0
        hi = s.hi if s.hi is not None else lo + 10
        return [str(int(lo)), str(int(min(hi, lo + 1)))]

    @staticmethod
    def _is_variant(s, owner: str = "") -> bool:
        """Parameters that may select a shader variant or other passes: ints with a define,
        every bool (blur on or off, say) and PASS_SELECTING; strings (modes) stay at their
        defaults."""
        return (s.kind is bool or (s.kind is int and bool(getattr(s, "define", None)))
                or (owner, s.name) in PASS_SELECTING)

    def _variants(self, effect: str) -> list[list[str]]:
        """The variant combinations of `effect` the soak runs: every variant parameter of the
        effect and the blur at its default, and each one in turn at its other value (the full
        product grew past the run's frames: 2^12 combinations with temporal accumulation and
        the geometric-normal switch). The random phase picks among these, so after the sweep
        no new program or target can appear."""
        params = [(owner, s) for owner in (effect, "blur", "composite")
                  for s in self.specs.get(owner, ()) if self._is_variant(s, owner)]
        base = [f"{owner}.{s.name}={self._default(s, owner)}" for owner, s in params]
        combos = [base]
        for i, (owner, s) in enumerate(params):
            for value in self._two(s, owner):
                if value != self._default(s, owner):
                    combos.append(base[:i] + [f"{owner}.{s.name}={value}"] + base[i + 1:])
        return combos

    def _default(self, s, owner: str = "") -> str:
        """`s`'s default as one of the two values `_two` gives (its lower one otherwise)."""
        two = self._two(s, owner)
        text = str(s.default).lower() if s.kind is bool else str(s.default)
        return text if text in two else two[0]

    def _value(self, s):
        if s.kind is str:
            return None  # modes and pipelines: a variant each, left at their defaults
        if self._is_variant(s):
            return self._two(s)[int(self.rng.integers(2))]
        lo = s.lo if s.lo is not None else 0
        hi = s.hi if s.hi is not None else lo + 10
        if s.kind is int:
            return str(int(self.rng.integers(lo, hi + 1)))
        return f"{self.rng.uniform(lo, min(hi, lo + 10 * max(abs(lo), 1))):.6g}"

    def next(self, frame: int):
        if frame < len(self.plan):
            return self.plan[frame]
        if frame % SWITCH_EVERY:
            return None
        effect = self.effects[self.rng.integers(len(self.effects))]
        view = self.views[self.rng.integers(len(self.views))]
        combos = self.combos[effect]
        overrides = list(combos[self.rng.integers(len(combos))])  # one the sweep ran
        for owner in (effect, "composite", "blur"):
            for s in self.specs.get(owner, ()):
                if not self._is_variant(s, owner) and self.rng.random() < 0.5 and \
                        (value := self._value(s)) is not None:
                    overrides.append(f"{owner}.{s.name}={value}")
        size = SIZES[self.rng.integers(len(SIZES))]
        return effect, view, overrides, size


def _soak_demo(scene: str, frames: int, seed: int) -> dict:
    """The demo in a GLFW window (needs a display): `frames` frames with scripted switching."""
    from kurv.effects import pipeline
    from kurv.tools.demo.app import open_demo
    from kurv.tools.demo.session import DemoOptions
    from kurv.tools.options import parse_override

    app = open_demo(DemoOptions(scene=scene, window="glfw", vsync=False))
    wnd, ctx = app.wnd, app.ctx
    ctx.gc_mode = "context_gc"
    session = app.session
    switcher, usage = Switcher(pipeline(), seed), Usage()
    time = 0.0
    for frame in range(frames):
        step = switcher.next(frame)
        if step is not None:
            effect, view, overrides, size = step
            session.set_effect(effect)
            session.set_view(view)
            session.config = session.config.with_layer(
                [parse_override(text) for text in overrides])
            if tuple(wnd.size) != size:
                wnd.size = size  # a real window resize: GLFW reports it back as an event
        time += 1 / 60
        wnd.render(time, 1 / 60)
        wnd.swap_buffers()
        if frame % 100 == 99:
            usage.sample(frame + 1, ctx, session.renderer.pool)
    bound = pool_bound(session.offscreen, session.config, session.camera(), pipeline())
    wnd.destroy()
    return {"samples": usage.samples, "pool_bound": bound, "warm_up": switcher.warm_up}


if __name__ == "__main__":
    print(json.dumps(_soak_demo(sys.argv[1], int(sys.argv[2]), int(sys.argv[3]))))
