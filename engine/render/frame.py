"""One frame under construction: the graph plus what effects need to add their passes.

`Frame.resource(name)` is how a pass asks for an input: if no pass writes it yet, the frame
builds the effect that makes it (the G-buffer for ``depth``, the curvature pass for
``curvature``, the selected AO effect for ``ao_raw``, and the AO effect plus, when its ``blur``
parameter is on, the shared blur for ``ao``). Unused resources are never built, and what is built
but not read is culled by the graph.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from kurv.effects import provider_of
from kurv.engine.render.graph import RenderGraph
from kurv.engine.scene.camera import Camera

NO_EFFECT = "none"


@dataclass
class FrameSettings:
    """The frame-level choices: which AO effect runs and which buffer is shown."""

    effect: str = NO_EFFECT
    view: str = "composite"


class Frame:
    """The frame being declared.

    Attributes:
        graph: the render graph the passes go into.
        rc: the RenderContext.
        effects: effect instances by name (their ``params`` are current).
        camera: the camera of this frame.
        size: frame size in pixels (width, height).
        scene: the GpuScene drawn by the G-buffer pass.
        settings: the FrameSettings.
    """

    def __init__(
        self,
        graph: RenderGraph,
        rc: Any,
        effects: dict[str, Any],
        camera: Camera,
        scene: Any,
        settings: FrameSettings,
    ):
        self.graph = graph
        self.rc = rc
        self.effects = effects
        self.camera = camera
        self.scene = scene
        self.settings = settings
        self._built: dict[str, str] = {}

    @property
    def size(self) -> tuple[int, int]:
        """Frame size in pixels (width, height)."""
        return self.graph.size

    @property
    def ao_effect(self) -> Any | None:
        """The selected AO effect instance, or None for ``effect = "none"``."""
        if self.settings.effect == NO_EFFECT:
            return None
        return self.effects[self.settings.effect]

    def gbuffer_outputs(self) -> tuple[str, ...]:
        """The extra targets the G-buffer pass writes in this frame: what the selected AO
        effect asks for (`Effect.gbuffer_outputs`), none without one."""
        effect = self.ao_effect
        return effect.gbuffer_outputs() if effect is not None else ()

    def build(self, name: str) -> str:
        """Build effect `name` once in this frame; its output resource name."""
        if name not in self._built:
            self._built[name] = self.effects[name].build(self)
        return self._built[name]

    def resource(self, name: str) -> str | None:
        """Make sure `name` is written in this frame; the resource it resolves to.

        Returns None for ``ao`` and ``ao_raw`` when no AO effect is selected (A = 0).
        Raises KeyError for a name nothing can make.
        """
        if self.graph.has(name):
            return self.graph.resolve(name)
        if name in ("ao_raw", "ao"):
            effect = self.ao_effect
            if effect is None:
                return None
            raw = self.build(effect.name)
            if name == "ao_raw":
                return raw
            if effect.blur_enabled:
                return self.build("blur")  # the blur effect reads ao_raw and writes ao
            self.graph.alias("ao", raw)
            return raw
        provider = provider_of(name)
        if provider is None:
            raise KeyError(f"nothing makes a resource named '{name}'")
        self.build(provider)
        if not self.graph.has(name):
            raise KeyError(f"effect '{provider}' did not make '{name}'")
        return self.graph.resolve(name)
