"""The effect plug-in interface.

An effect is one module in effects/ with a subclass of `Effect`, plus its shaders in shaders/.
It declares its parameters as a dataclass (see engine/params.py), owns its programs and noise
textures, and adds its passes to the frame in `build(frame) -> name of its output`. The registry
(effects/__init__.py) finds it by itself: nothing else needs editing.

Kinds of effect:
  * AO effects (``is_ao = True``) write ``ao_raw`` (occlusion A in [0, 1], 0 = open) and appear
    in every effect selector (``--effect``, the scene file's ``effect``, the demo's panel).
  * Provider effects list the resources they can make in ``provides`` (the G-buffer, the
    curvature pass); the frame builds them on demand when something reads those names.
  * An AO effect may ask the G-buffer pass to write extra targets while it rasterises
    (`gbuffer_outputs`, e.g. ``curvature`` from the surface's own derivatives); its passes then
    find them already written through `Frame.resource`.
  * Post effects (blur, composite) are called by the renderer.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from kurv.engine.params import shader_defines

if TYPE_CHECKING:
    from kurv.engine.render.frame import Frame


@dataclass
class NoParams:
    """For effects without parameters."""


class Effect:
    """Base class of all effects.

    Class attributes:
        name: registry key, scene-file table name (``[params.<name>]``) and ``--set`` prefix.
        label: a short human-readable name for the UI.
        Params: the parameters dataclass.
        is_ao: True for AO effects (selectable; write ``ao_raw``).
        provides: resources this effect makes on demand.
        presets: named parameter sets, e.g. ``{"4x4": {"directions": 4, "steps": 4}}``.
    """

    name: ClassVar[str] = ""
    label: ClassVar[str] = ""
    Params: ClassVar[type] = NoParams
    is_ao: ClassVar[bool] = False
    provides: ClassVar[tuple[str, ...]] = ()
    presets: ClassVar[dict[str, dict[str, Any]]] = {}

    def __init__(self, rc: Any):
        self.rc = rc
        self.params = self.Params()

    def build(self, frame: Frame) -> str:
        """Add this effect's passes to `frame.graph`; return the name of its main output."""
        raise NotImplementedError

    def gbuffer_outputs(self) -> tuple[str, ...]:
        """Extra resources this AO effect wants the G-buffer pass to write, for its parameters.

        The frame asks the selected AO effect before the G-buffer pass is declared; the names
        must be among ``GBuffer.optional_outputs`` (effects/gbuffer.py), e.g. ``("curvature",)``.
        Default: none, and the G-buffer pass is the plain one.
        """
        return ()

    def draw_on_geometry(self, pc: Any, program: Any) -> None:
        """Clear the pass's targets to 0, then draw the full-screen triangle with `program`.

        For full-screen passes declared with ``depth_test="zbuffer"``: only pixels with
        geometry are shaded, and the background keeps the cleared 0 (occlusion 0, curvature
        (0, 0)) without running the fragment shader there.
        """
        pc.framebuffer.clear()  # colour only: the depth attachment is read-only (depth mask off)
        self.rc.draw_fullscreen(program)

    def program(self, fragment: str, vertex: str = "fullscreen.vert", **defines: Any):
        """This effect's program for `fragment`, with the define-parameters' current variant."""
        all_defines = shader_defines(self.params)
        all_defines.update({k: str(v) for k, v in defines.items()})
        return self.rc.shaders.program(fragment, vertex, all_defines)

    @property
    def blur_enabled(self) -> bool:
        """Whether the shared depth-aware blur follows this effect (its ``blur`` parameter)."""
        return bool(getattr(self.params, "blur", False))
