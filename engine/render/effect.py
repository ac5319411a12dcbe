"""The effect interface the engine knows: an object that owns GL state and adds passes to a frame.

An effect (kurv.effects has them all) is constructed once per renderer with the
`RenderContext`, owns what it creates there (programs come from the shared shader library;
noise textures and samplers are its own and go in `release`), declares its parameters as a
frozen dataclass (`Params`, see engine/params.py) and, every frame, adds its passes to the
frame's graph with the parameters of that frame handed in. It holds no parameter state of its
own: the frame's `FrameConfig` does. What an effect's `add` method takes and returns is between
the effects and the recipe that calls them (kurv.effects.recipe); the engine calls only
`__init__` and `release`.

An effect is generic in its parameters: ``class Blur(Effect[BlurParams])`` declares them once,
as the type argument, from which the class's `Params` is derived (an effect without parameters
is a plain ``Effect``, with `NoParams`), so ``frame.params(blur)`` is a `BlurParams` to the type
checker and an effect's methods take ``params: BlurParams`` without `Any`.
"""

from __future__ import annotations

from dataclasses import dataclass, is_dataclass
from typing import TYPE_CHECKING, Any, ClassVar, Generic, TypeVar, get_args

from kurv.engine.params import shader_defines

if TYPE_CHECKING:
    import moderngl

    from kurv.engine.render.context import RenderContext
    from kurv.engine.render.frame_declaration import Frame
    from kurv.engine.render.graph import Pass, PassContext


@dataclass(frozen=True)
class NoParams:
    """For effects without parameters."""


P = TypeVar("P")  # an effect's parameters: a frozen dataclass of `param` fields


class Effect(Generic[P]):
    """Base class of all effects, generic in their parameters (``Effect[BlurParams]``).

    Class attributes:
        name: registry key, scene-file table name (``[params.<name>]``) and ``--set`` prefix.
        label: a short human-readable name for the UI.
        Params: the frozen parameters dataclass: the class's type argument (derived, never
            assigned), or its type variable's bound for a generic base (`AOEffect`'s
            `AOParams`), else inherited (`NoParams`).
        presets: named parameter sets, e.g. ``{"4x4": {"directions": 4, "steps": 4}}``.
    """

    name: ClassVar[str] = ""
    label: ClassVar[str] = ""
    Params: ClassVar[type] = NoParams
    presets: ClassVar[dict[str, dict[str, Any]]] = {}

    def __init_subclass__(cls, **kwargs: Any) -> None:
        super().__init_subclass__(**kwargs)
        if "Params" in cls.__dict__:
            raise TypeError(f"{cls.__name__}: the parameters are the type argument "
                            f"(class {cls.__name__}(Effect[{cls.Params.__name__}])), not a "
                            "Params attribute")
        for base in cls.__dict__.get("__orig_bases__", ()):
            for arg in get_args(base)[:1]:
                declared = getattr(arg, "__bound__", None) if isinstance(arg, TypeVar) else arg
                if isinstance(declared, type) and is_dataclass(declared):
                    cls.Params = declared

    def __init__(self, rc: RenderContext):
        self.rc = rc

    def program(self, fragment: str, params: P | None = None, *, vertex: str = "fullscreen.vert",
                **defines: Any) -> moderngl.Program:
        """The program for `fragment` in the variant that `params`' define-parameters select,
        plus `defines` (from the shared shader library, which owns and caches it). A define
        that a parameter declares is not given again here (it would silently win): ValueError."""
        all_defines = shader_defines(params) if params is not None else {}
        shadowed = sorted(all_defines.keys() & defines.keys())
        if shadowed:
            raise ValueError(f"{type(self).__name__}: {', '.join(shadowed)} is declared by a "
                             "parameter and given again")
        all_defines.update({k: str(v) for k, v in defines.items()})
        return self.rc.shaders.program(fragment, vertex, all_defines)

    def add_pass(self, frame: Frame, name: str, **kwargs: Any) -> Pass:
        """Declare a pass of this effect (`RenderGraph.add_pass`); its owner is this effect, or
        the one the frame works on behalf of (`Frame.on_behalf_of`)."""
        return frame.graph.add_pass(name, owner=frame.owner or self.name, **kwargs)

    def draw_on_geometry(self, pc: PassContext, program: moderngl.Program) -> None:
        """Clear the pass's targets to 0, then draw the full-screen triangle with `program`.

        For full-screen passes declared with a ``depth_test`` (the G-buffer's ``zbuffer``):
        only pixels with geometry are shaded, and the background keeps the cleared 0 without
        running the fragment shader there.
        """
        pc.framebuffer.clear()  # colour only: the depth attachment is read-only (depth mask off)
        self.rc.draw_fullscreen(program, pc.size)

    def release(self) -> None:
        """Free the GL objects this effect made itself (noise textures, samplers). Programs
        belong to the shader library. Idempotent."""
