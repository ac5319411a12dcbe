"""The render graph: one explicit frame of named passes and textures.

A renderer declares the frame's passes in order, every frame. Each pass names the textures it
reads (sampler uniform -> resource) and the textures it writes (resource -> `TextureDesc`, sized
relative to the frame). `compile()` checks the frame (every read has an earlier writer, every
transient texture exactly one writer), culls passes whose outputs nobody reads, and computes each
texture's last use; `execute()` runs the live passes in order, taking textures from a
`TexturePool` and giving them back after their last use, and wraps every pass in a GL debug scope
and a profiler scope named after the pass.

Imported targets (the window or an offscreen image) are side effects: passes writing them always
run, and several passes may draw into one in order (composite, then the UI).
A full-screen pass may also name a depth texture to test against (`depth_test`, e.g. the
G-buffer's ``zbuffer``): it is attached read-only and only pixels with geometry are shaded.
Because the frame is rebuilt every time, switching an effect, a view or the size needs no
invalidation code.

History resources (`add_history`, engine/render/history.py) are the one thing that outlives a
frame: a pass writes one like a transient texture, and the next frame's passes read those
contents under ``previous(name)``, from the `HistoryStore` handed to `execute` (which owns the
textures and says in ``PassContext.history_valid`` whether last frame's contents survived).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any, Protocol

from kurv.engine.render.history import HistoryStore, previous
from kurv.engine.render.resources import TextureDesc, TexturePool


class GraphError(Exception):
    """A frame that is wrongly put together (a bug in a renderer or effect, not user input)."""


class Profiler(Protocol):
    """What the executor needs of a profiler (see engine/profiling/profiler.py)."""

    def scope(self, name: str) -> contextlib.AbstractContextManager: ...


class NullProfiler:
    """A profiler that measures nothing: the executor's hook when profiling is off, with the
    interface of engine/profiling/profiler.py's `Profiler` that the tools and the demo read."""

    mode = "off"
    calibration = None
    samples: tuple[Any, ...] = ()
    dropped_frames = 0

    def begin_frame(self) -> None:
        """Start a frame (nothing to do)."""

    def scope(self, name: str) -> contextlib.AbstractContextManager:
        """A scope that does nothing."""
        return contextlib.nullcontext()

    def end_frame(self) -> None:
        """End a frame (nothing to do)."""

    def rolling(self) -> dict[str, Any]:
        """No statistics."""
        return {}

    def history(self) -> dict[str, list[float]]:
        """No history."""
        return {}

    def frame_timing(self) -> None:
        """No statistics."""
        return None

    def resolve(self, max_pending: int = 0) -> None:
        """Nothing pending."""

    def clear(self) -> None:
        """Nothing to clear."""

    def close(self) -> None:
        """Nothing to release."""

    def describe(self) -> str:
        """The mode in words."""
        return "off"


@dataclass
class ImportedTarget:
    """A framebuffer owned outside the graph (the window, an offscreen image)."""

    name: str
    framebuffer: Any
    size: tuple[int, int]


@dataclass
class Pass:
    """One pass of the frame. Built by `RenderGraph.add_pass`."""

    name: str
    reads: dict[str, str]
    writes: dict[str, TextureDesc | None]
    run: Callable[[PassContext], None]
    program: Any = None
    depth_test: str | None = None
    owner: str = ""

    @property
    def inputs(self) -> tuple[str, ...]:
        """Every resource the pass reads: its sampled textures and its depth-test attachment."""
        return (*self.reads.values(), *([self.depth_test] if self.depth_test else []))


@dataclass
class PassContext:
    """What a pass's `run` gets: the context, the bound framebuffer and its size in pixels (the
    pass's inputs are bound to its program already)."""

    ctx: Any
    framebuffer: Any
    size: tuple[int, int]
    # For each history the pass reads (by history name): whether last frame's contents are
    # valid (False after a reset, a resize or a frame that did not write it).
    history_valid: dict[str, bool] = field(default_factory=dict)


@dataclass(frozen=True)
class CompiledGraph:
    """The result of `compile()`: live passes in order and each resource's last use."""

    live: tuple[Pass, ...]
    culled: tuple[Pass, ...]
    last_use: dict[str, int]
    descs: dict[str, TextureDesc]
    exports: frozenset[str]
    history: dict[str, TextureDesc] = field(default_factory=dict)  # history name -> desc


class RenderGraph:
    """Declare a frame's passes and resources, then compile and execute them.

    Args:
        size: the frame size in pixels (width, height); texture scales are relative to it.
    """

    def __init__(self, size: tuple[int, int]):
        self.size = (int(size[0]), int(size[1]))
        self._passes: list[Pass] = []
        self._imports: dict[str, ImportedTarget] = {}
        self._exports: set[str] = set()
        self._writer: dict[str, Pass] = {}
        self._history: dict[str, TextureDesc] = {}  # history name -> its descriptor
        self._compiled: CompiledGraph | None = None
        # What the frame's recipe called its buffers: export name -> resource (the renderer
        # reads exported buffers back through it).
        self.buffers: dict[str, str] = {}

    # -- declaration -------------------------------------------------------------------------

    def import_target(self, name: str, framebuffer: Any, size: tuple[int, int]) -> None:
        """Make an external framebuffer writable by passes under `name` (a side effect)."""
        if name in self._imports or name in self._writer:
            raise GraphError(f"resource '{name}' is declared twice")
        self._imports[name] = ImportedTarget(name, framebuffer, (int(size[0]), int(size[1])))

    def add_history(self, name: str, desc: TextureDesc) -> str:
        """Declare `name` a history resource (module docstring): one pass of this frame writes
        it with `desc`; passes read last frame's contents as the returned name (``previous``).
        """
        if name in self._history or name in self._writer or name in self._imports:
            raise GraphError(f"resource '{name}' is declared twice")
        if desc.depth:
            raise GraphError(f"history '{name}' cannot be a depth texture")
        self._history[name] = desc
        return previous(name)

    def history_of(self, resource: str) -> str | None:
        """The history whose previous-frame contents `resource` names, or None."""
        for name in self._history:
            if previous(name) == resource:
                return name
        return None

    def add_pass(
        self,
        name: str,
        *,
        writes: dict[str, TextureDesc | None],
        run: Callable[[PassContext], None],
        reads: dict[str, str] | None = None,
        program: Any = None,
        depth_test: str | None = None,
        owner: str = "",
    ) -> Pass:
        """Declare a pass.

        Args:
            name: the pass name (also its profiler label and debug-scope name).
            writes: resource -> descriptor for transient textures, or None for an imported target.
                The order is the order of the colour attachments (fragment output locations).
            run: called with a `PassContext` when the pass executes.
            reads: sampler uniform -> resource; the executor binds these textures to `program`.
            program: the shader program whose samplers `reads` names.
            depth_test: a depth texture written earlier (e.g. ``zbuffer``), attached read-only
                with the depth test on (GREATER, no depth writes): the full-screen triangle of
                shaders/fullscreen.vert lies on the far plane, so only pixels where geometry
                was drawn are shaded, and blocks without any skip the fragment shader. The pass
                still owns its colour targets: pixels it does not shade keep what was there.
            owner: the effect that declared the pass (`Effect.add_pass` fills it in); the
                profiler groups passes by it.
        """
        if any(p.name == name for p in self._passes):
            raise GraphError(f"pass '{name}' is declared twice")
        if not writes:
            raise GraphError(f"pass '{name}' writes nothing")
        reads = dict(reads or {})
        if reads and program is None:
            raise GraphError(f"pass '{name}' reads textures but has no program to bind them to")
        for res in reads.values():
            if res not in self._writer and self.history_of(res) is None:
                raise GraphError(f"pass '{name}' reads '{res}', which no earlier pass writes")
        if depth_test is not None:
            writer = self._writer.get(depth_test)
            desc = writer.writes[depth_test] if writer is not None else None
            if desc is None or not desc.depth:
                raise GraphError(f"pass '{name}' depth-tests against '{depth_test}', which no "
                                 "earlier pass writes as a depth texture")
            if any(d is not None and d.depth for d in writes.values()):
                raise GraphError(f"pass '{name}' writes a depth texture and depth-tests too")
        for res, desc in writes.items():
            imported = res in self._imports
            if desc is None and not imported:
                raise GraphError(f"pass '{name}' writes '{res}' without a descriptor")
            if desc is not None and imported:
                raise GraphError(f"pass '{name}' gives a descriptor for imported '{res}'")
            if not imported and res in self._writer:
                raise GraphError(
                    f"'{res}' is written by both '{self._writer[res].name}' and '{name}'"
                )
            if res in self._history and desc != self._history[res]:
                raise GraphError(f"pass '{name}' writes history '{res}' with another "
                                 "descriptor than it was declared with")
        p = Pass(name, reads, dict(writes), run, program, depth_test=depth_test, owner=owner)
        self._passes.append(p)
        for res in writes:
            self._writer.setdefault(res, p)
        self._compiled = None
        return p

    def desc(self, name: str) -> TextureDesc:
        """The descriptor of transient resource `name`, as its writer declared it."""
        writer = self._writer.get(name)
        desc = writer.writes.get(name) if writer is not None else None
        if desc is None:
            raise GraphError(f"'{name}' is not a transient resource of this frame")
        return desc

    def export(self, name: str) -> None:
        """Keep `name` alive to the end of the frame so it can be read back; its writers run."""
        if name not in self._writer:
            raise GraphError(f"cannot export '{name}': no pass writes it")
        self._exports.add(name)
        self._compiled = None

    @property
    def passes(self) -> tuple[Pass, ...]:
        """All declared passes, in order."""
        return tuple(self._passes)

    # -- compilation -------------------------------------------------------------------------

    def compile(self) -> CompiledGraph:
        """Cull dead passes and compute lifetimes. Idempotent until the graph changes."""
        if self._compiled is not None:
            return self._compiled
        needed = set(self._exports)
        live: list[Pass] = []
        for p in reversed(self._passes):
            side_effect = any(res in self._imports for res in p.writes)
            if side_effect or needed.intersection(p.writes):
                live.append(p)
                needed.update(p.inputs)
        live.reverse()
        culled = tuple(p for p in self._passes if p not in live)
        last_use: dict[str, int] = {}
        descs: dict[str, TextureDesc] = {}
        for i, p in enumerate(live):
            for res in (*p.inputs, *p.writes):
                last_use[res] = i
            for res, desc in p.writes.items():
                if desc is not None and res not in self._history:
                    descs[res] = desc
        self._compiled = CompiledGraph(
            tuple(live), culled, last_use, descs, frozenset(self._exports), dict(self._history)
        )
        return self._compiled

    # -- execution ---------------------------------------------------------------------------

    def execute(
        self,
        ctx: Any,
        pool: TexturePool,
        profiler: Any = None,
        history: HistoryStore | None = None,
    ) -> dict[str, Any]:
        """Run the live passes in order.

        Args:
            ctx: the moderngl context (None is allowed for tests with fake resources).
            pool: where transient textures and framebuffers come from.
            profiler: wraps each pass in ``profiler.scope(name)``; None means no profiling.
            history: the store of the history resources (needed when the frame has any); the
                caller ends its frame (`HistoryStore.end_frame`) after reading the exports.

        Returns:
            The exported textures by name. They stay valid until the next frame is executed.
        """
        compiled = self.compile()
        profiler = profiler or NullProfiler()
        if compiled.history and history is None:
            raise GraphError("the frame has history resources but no history store")
        textures: dict[str, Any] = {}
        valid: dict[str, bool] = {}
        for i, p in enumerate(compiled.live):
            for res, desc in p.writes.items():
                if desc is not None and res in compiled.history:
                    assert history is not None
                    textures[res] = history.write(res, desc, desc.resolve(self.size))
                elif desc is not None:
                    textures[res] = pool.acquire(desc, desc.resolve(self.size))
            for res in p.reads.values():
                name = self.history_of(res)
                if name is not None and res not in textures:
                    assert history is not None
                    desc = compiled.history[name]
                    textures[res], valid[name] = history.read(name, desc,
                                                              desc.resolve(self.size))
            framebuffer, size = self._framebuffer_for(p, textures, pool)
            read_history = {n: valid[n] for n in map(self.history_of, p.reads.values())
                            if n is not None}
            with _debug_scope(ctx, p.name), profiler.scope(p.name):
                if ctx is not None:
                    ctx.enable_only(ctx.DEPTH_TEST if p.depth_test else 0)
                    if p.depth_test:
                        ctx.depth_func = ">"
                if framebuffer is not None:
                    if p.depth_test:
                        framebuffer.depth_mask = False  # read-only: the depth is another's
                    framebuffer.use()
                for unit, (uniform, res) in enumerate(p.reads.items()):
                    textures[res].use(unit)
                    if uniform in p.program:
                        p.program[uniform] = unit
                p.run(PassContext(ctx, framebuffer, size, read_history))
                if ctx is not None and p.depth_test:
                    ctx.depth_func = "<"  # the GL default, which depth-writing passes expect
            for res, last in compiled.last_use.items():
                if (last == i and res in textures and res not in compiled.exports
                        and res not in compiled.history and self.history_of(res) is None):
                    pool.release(textures[res])
        exported = {res: textures[res] for res in compiled.exports}
        for res, tex in exported.items():
            if res not in compiled.history:
                pool.release(tex)  # contents stay intact until the pool hands it out again
        return exported

    def _framebuffer_for(self, p: Pass, textures: dict[str, Any], pool: TexturePool):
        imported = [self._imports[r] for r in p.writes if r in self._imports]
        if imported:
            if len(p.writes) > 1:
                raise GraphError(f"pass '{p.name}' mixes an imported target with other outputs")
            return imported[0].framebuffer, imported[0].size
        descs = {r: d for r, d in p.writes.items() if d is not None}  # no imports: all transient
        colors = [textures[r] for r, d in descs.items() if not d.depth]
        depth = [textures[r] for r, d in descs.items() if d.depth]
        if p.depth_test:
            depth.append(textures[p.depth_test])
        if len(depth) > 1:
            raise GraphError(f"pass '{p.name}' writes more than one depth texture")
        first = next(iter(descs.values()))
        return pool.framebuffer(colors, depth[0] if depth else None), first.resolve(self.size)

    # -- description -------------------------------------------------------------------------

    def describe(self) -> str:
        """A readable listing of the live and culled passes and the textures they use."""
        compiled = self.compile()
        lines = [f"frame {self.size[0]}x{self.size[1]}: {len(compiled.live)} live passes"]
        for i, p in enumerate(compiled.live):
            reads = ", ".join(p.reads.values()) or "-"
            if p.depth_test:
                reads += f" (depth test: {p.depth_test})"
            writes = ", ".join(
                f"{r} ({d.describe(self.size)})" if d else f"{r} (imported)"
                for r, d in p.writes.items()
            )
            lines.append(f"  {i}. {p.name}: reads {reads}; writes {writes}")
        for name, desc in self._history.items():
            lines.append(f"  history: {name} ({desc.describe(self.size)}, kept for the next "
                         "frame)")
        for p in compiled.culled:
            lines.append(f"  culled: {p.name}")
        return "\n".join(lines)

    def to_dot(self) -> str:
        """The frame as a Graphviz digraph (passes as boxes, resources as ellipses)."""
        compiled = self.compile()
        live = {p.name for p in compiled.live}
        out = ["digraph frame {", "  rankdir=LR;"]
        for p in self._passes:
            style = "" if p.name in live else ", style=dashed"
            out.append(f'  "{p.name}" [shape=box{style}];')
            out.extend(f'  "{r}" -> "{p.name}";' for r in p.inputs)
            out.extend(f'  "{p.name}" -> "{r}";' for r in p.writes)
        out.append("}")
        return "\n".join(out)


@contextlib.contextmanager
def _debug_scope(ctx: Any, name: str) -> Iterator[None]:
    # KHR_debug groups show up in RenderDoc/Nsight captures; moderngl skips them if unsupported.
    if ctx is None or not getattr(ctx, "supports_debug_scopes", False):
        yield
        return
    with ctx.debug_scope(name):
        yield
