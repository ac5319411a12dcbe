"""What every AO effect is: `AOEffect`, with the parameters all of them share (`AOParams`).

An AO effect is one module in effects/ with a subclass of `AOEffect` (plus its shaders in
shaders/); the registry (effects/__init__.py) finds it by itself and the frame recipe
(effects/recipe.py) runs whichever one the frame's ``effect`` setting names:

  * its parameters subclass `AOParams`, so every AO effect has the same ``radius`` (world units,
    the same meaning as the ray-traced reference's; unset by default, when the frame-level
    ``radius`` of effects/frame_settings.py applies) and ``blur`` (the shared depth-aware blur after
    it), declared once here; they are its class's type argument (``class HBAO(AOEffect[
    HBAOParams])``: declared once, `Params` is derived from it and its methods take ``params:
    HBAOParams``). The recipe resolves the radius before it calls `add`: there,
    ``params.radius`` is always the radius this frame runs with, in world units;
  * `gbuffer_inputs(params)` names what its passes read of the G-buffer (effects/gbuffer.py
    `INPUTS`: ``depth`` and ``normal`` by default), so that the pass writes nothing else;
  * `gbuffer_extras(params)` names extra targets it wants the G-buffer pass to write while it
    rasterises (per-fragment derivatives no later pass can see); default none;
  * `add(frame, params, gbuffer)` adds its passes, reading the G-buffer's resources (a
    `GBuffer`, effects/gbuffer.py: ``gbuffer.depth``, ``gbuffer.extra(EXTRA)``), and returns
    the buffers it made as `AOBuffers`: always ``ao_raw`` (occlusion A in [0, 1], 0 = open),
    and the ``curvature`` when it computed one on the way that the frame can show; a one-pass
    estimator is `add_ao_pass` (its program, its uniforms and its own textures);
  * `add_blur(frame, params, ao_raw, gbuffer)` makes ``ao`` when its ``blur`` is on: the shared
    blur, unless the effect has a denoiser of its own (GTAO's);
  * ``accumulate`` (declared here for all) has the recipe add the temporal accumulation
    (effects/temporal.py) between ``ao_raw`` and the blur, and the effect turn its noise by
    the frame index (`ao_common.noise_frame`).

"No AO" is an AO effect too (effects/none.py): every frame has the same shape.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable, Mapping
from contextlib import AbstractContextManager
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, TypeVar

from kurv.effects.ao_common import (
    accumulate_param,
    ao_texture,
    blur_param,
    normal_map_param,
    radius_param,
)
from kurv.effects.blur import Blur
from kurv.engine.render.effect import Effect
from kurv.engine.render.uniforms import set_uniforms

if TYPE_CHECKING:
    from kurv.effects.gbuffer import GBuffer, GBufferExtra, GBufferInput
    from kurv.engine.render.frame_declaration import Frame
    from kurv.engine.render.graph import PassContext
    from kurv.engine.render.resources import TextureDesc


@dataclass(frozen=True)
class AOBuffers:
    """What an AO effect's `AOEffect.add` made, as resources of the frame's graph: ``ao_raw``
    (occlusion A in [0, 1], 0 = open) and, where it computed one on the way, the ``curvature``
    (k_max, k_min) the frame can show."""

    ao_raw: str
    curvature: str | None = None

    def by_name(self) -> dict[str, str]:
        """The buffers made, by export name (what the frame's buffers take from the effect)."""
        return {"ao_raw": self.ao_raw,
                **({"curvature": self.curvature} if self.curvature is not None else {})}


@dataclass(frozen=True)
class AOParams:
    """The parameters every AO effect has (its own dataclass adds the rest)."""

    radius: float | None = radius_param()  # None: the frame's (resolved before `add`)
    blur: bool = blur_param()
    normal_map: bool = normal_map_param()
    accumulate: bool = accumulate_param()

    @property
    def world_radius(self) -> float:
        """The radius this frame runs with, world units: inside `AOEffect.add` always set (the
        recipe resolves an unset one to the frame's before it calls the effect)."""
        if self.radius is None:
            raise ValueError("the radius is resolved by the frame recipe before add()")
        return self.radius


AP = TypeVar("AP", bound=AOParams)  # an AO effect's parameters (its `Params`)


class AOEffect(Effect[AP]):
    """Base class of the AO effects (see the module docstring), generic in their parameters."""

    def gbuffer_inputs(self, params: AP) -> tuple[GBufferInput, ...]:
        """What this effect's passes read of the G-buffer, for `params` (names of
        effects/gbuffer.py `INPUTS`)."""
        return ("depth", "normal")

    def blur_inputs(self, params: AP) -> tuple[GBufferInput, ...]:
        """What `add_blur` reads of the G-buffer: the shared blur is guided by the depth."""
        return ("depth",)

    def gbuffer_extras(self, params: AP) -> tuple[GBufferExtra, ...]:
        """Extra targets this effect wants the G-buffer pass to write, for `params`."""
        return ()

    def add(self, frame: Frame, params: AP, gbuffer: GBuffer) -> AOBuffers:
        """Add this effect's passes; the buffers made (``ao_raw`` at least)."""
        raise NotImplementedError

    def add_ao_pass(self, frame: Frame, program: Any, gbuffer: GBuffer, *,
                    uniforms: Callable[[PassContext], Mapping[str, Any]],
                    reads: Mapping[str, str] | None = None,
                    textures: Mapping[str, Callable[[Any], Any]] | None = None,
                    writes: Mapping[str, TextureDesc] | None = None, name: str = "",
                    around: Callable[[], AbstractContextManager[Any]] | None = None,
                    ) -> AOBuffers:
        """The pass an AO estimator is: full-screen `program` on the covered pixels only
        (depth-tested against the G-buffer's ``zbuffer``; A = 0 elsewhere), writing ``ao_raw``
        (and `writes`).

        Args:
            frame: the frame being declared.
            program: the estimator's program (`self.program(...)`, the variant of its params).
            gbuffer: the G-buffer's resources.
            uniforms: this frame's uniform values, given the pass's context (its size); set
                before the draw, skipping any the variant compiled out.
            reads: sampler -> resource, bound by the graph; default the G-buffer's depth and
                normal as ``u_depth`` and ``u_normal``.
            textures: sampler -> the effect's own texture (its noise tile's `texture`), bound
                by the graph after `reads`: no texture-unit arithmetic here.
            writes: more targets beside ``ao_raw`` (GTAO's edges).
            name: the pass's name (default the effect's).
            around: a context manager the draw runs in (the curvature estimator's samplers).

        Returns:
            ``AOBuffers("ao_raw")``, what `add` returns for a one-pass estimator.
        """
        def run(pc: PassContext) -> None:
            set_uniforms(program, dict(uniforms(pc)))
            with around() if around is not None else contextlib.nullcontext():
                self.draw_on_geometry(pc, program)

        if reads is None:
            reads = {"u_depth": gbuffer.depth, "u_normal": gbuffer.normal}
        self.add_pass(frame, name or self.name, reads=dict(reads),
                      writes={"ao_raw": ao_texture(frame, gbuffer), **(writes or {})}, run=run,
                      program=program, depth_test=gbuffer.zbuffer,
                      textures=dict(textures or {}))
        return AOBuffers("ao_raw")

    def add_blur(self, frame: Frame, params: AP, ao_raw: str, gbuffer: GBuffer) -> str:
        """Add the passes that make ``ao`` from this effect's `ao_raw` (a resource) when its
        ``blur`` is on, guided by `gbuffer`; the resource written. Default: the shared
        depth-aware blur (effects/blur.py); an effect with a denoiser of its own (GTAO's)
        overrides this."""
        return frame.effect(Blur).add(frame, ao_raw, gbuffer.depth, gbuffer.depth_channel)
