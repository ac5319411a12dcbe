"""The frame a recipe declares: the graph plus everything its effects need to add their passes.

A `Frame` is made by the renderer for one frame and handed to the pipeline's recipe
(kurv.effects.recipe), which calls the effects in order, each adding passes to `graph` and
returning the names of the resources it wrote. The frame carries the configuration of this
frame (`config`: settings and every effect's parameters), the camera, the scene, which buffers
the caller wants to read back (`exports`) and the overlays to draw last (the demo's UI).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Iterator, Mapping, Sequence
from typing import Any, TypeVar

from kurv.engine.config import FrameConfig
from kurv.engine.render.effect import Effect, P
from kurv.engine.render.graph import RenderGraph
from kurv.engine.scene.camera import Camera

E = TypeVar("E", bound=Effect)


class Frame:
    """One frame being declared.

    Attributes:
        graph: the render graph the passes go into.
        rc: the RenderContext.
        config: this frame's settings and parameters.
        camera: the camera of this frame.
        scene: the GpuScene the G-buffer draws (None: nothing to draw).
        exports: buffer names the caller reads back after the frame.
        frame_index: frames since the renderer's history began (0 on the first frame and
            after a reset; temporal effects turn their noise by it).
    """

    def __init__(self, graph: RenderGraph, rc: Any, effects: Mapping[str, Effect],
                 config: FrameConfig, camera: Camera, scene: Any,
                 exports: Sequence[str] = (),
                 overlays: Sequence[Callable[[Frame], None]] = (), frame_index: int = 0):
        self.graph = graph
        self.rc = rc
        self.config = config
        self.camera = camera
        self.scene = scene
        self.exports = tuple(exports)
        self.frame_index = frame_index
        self._effects = effects
        self._overlays = tuple(overlays)
        self._owners: list[str] = []

    @property
    def size(self) -> tuple[int, int]:
        """Frame size in pixels (width, height)."""
        return self.graph.size

    @property
    def settings(self) -> Any:
        """The frame-level settings of this frame."""
        return self.config.settings

    def effect(self, cls: type[E]) -> E:
        """The renderer's instance of effect class `cls`."""
        found = self._effects.get(cls.name)
        if not isinstance(found, cls):
            raise KeyError(f"the renderer has no effect {cls.__name__}")
        return found

    def effect_named(self, name: str) -> Effect:
        """The renderer's instance of the effect registered as `name`."""
        return self._effects[name]

    def params(self, effect: Effect[P] | type[Effect[P]]) -> P:
        """This frame's parameters of `effect` (an instance or its class): its `Params`."""
        return self.config.of(effect.name)

    @property
    def owner(self) -> str | None:
        """The effect on whose behalf passes are being added (see `on_behalf_of`), or None."""
        return self._owners[-1] if self._owners else None

    @contextlib.contextmanager
    def on_behalf_of(self, effect: Effect) -> Iterator[None]:
        """Passes added inside belong to `effect` (the AO effect's blur and curvature pass are
        its work: the profiler counts them in its cost)."""
        self._owners.append(effect.name)
        try:
            yield
        finally:
            self._owners.pop()

    def add_overlays(self) -> None:
        """Let each overlay add its passes (drawn over the output target, after the rest)."""
        for overlay in self._overlays:
            overlay(self)
