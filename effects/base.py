"""What every AO effect is: `AOEffect`, with the parameters all of them share (`AOParams`).

An AO effect is one module in effects/ with a subclass of `AOEffect` (plus its shaders in
shaders/); the registry (effects/__init__.py) finds it by itself and the frame recipe
(effects/recipe.py) runs whichever one the frame's ``effect`` setting names:

  * its parameters subclass `AOParams`, so every AO effect has the same ``radius`` (world units,
    the same meaning as the ray-traced reference's; unset by default, when the frame-level
    ``radius`` of effects/frame_settings.py applies) and ``blur`` (the shared depth-aware blur after
    it), declared once here. The recipe resolves the radius before it calls `add`: there,
    ``params.radius`` is always the radius this frame runs with, in world units;
  * `gbuffer_inputs(params)` names what its passes read of the G-buffer (effects/gbuffer.py
    `INPUTS`: ``depth`` and ``normal`` by default), so that the pass writes nothing else;
  * `gbuffer_extras(params)` names extra targets it wants the G-buffer pass to write while it
    rasterises (per-fragment derivatives no later pass can see); default none;
  * `add(frame, params, gbuffer)` adds its passes, reading the G-buffer's resources, and
    returns the buffers it made: always ``ao_raw`` (occlusion A in [0, 1], 0 = open), and any
    other it computed on the way that the frame can show (``curvature``);
  * `add_blur(frame, params, buffers)` makes ``ao`` when its ``blur`` is on: the shared blur,
    unless the effect has a denoiser of its own (GTAO's);
  * ``accumulate`` (declared here for all) has the recipe add the temporal accumulation
    (effects/temporal.py) between ``ao_raw`` and the blur, and the effect turn its noise by
    the frame index (`ao_common.noise_frame`).

"No AO" is an AO effect too (effects/none.py): every frame has the same shape.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

from kurv.effects.ao_common import accumulate_param, blur_param, normal_map_param, radius_param
from kurv.effects.blur import Blur
from kurv.effects.gbuffer import depth_channel
from kurv.engine.render.effect import Effect

if TYPE_CHECKING:
    from kurv.effects.gbuffer import GBufferExtra
    from kurv.engine.render.frame_declaration import Frame


@dataclass(frozen=True)
class AOParams:
    """The parameters every AO effect has (its own dataclass adds the rest)."""

    radius: float = radius_param()
    blur: bool = blur_param()
    normal_map: bool = normal_map_param()
    accumulate: bool = accumulate_param()


class AOEffect(Effect):
    """Base class of the AO effects (see the module docstring)."""

    Params: ClassVar[type[AOParams]] = AOParams

    def gbuffer_inputs(self, params: Any) -> tuple[str, ...]:
        """What this effect's passes read of the G-buffer, for `params` (names of
        effects/gbuffer.py `INPUTS`)."""
        return ("depth", "normal")

    def blur_inputs(self, params: Any) -> tuple[str, ...]:
        """What `add_blur` reads of the G-buffer: the shared blur is guided by the depth."""
        return ("depth",)

    def gbuffer_extras(self, params: Any) -> tuple[GBufferExtra, ...]:
        """Extra targets this effect wants the G-buffer pass to write, for `params`."""
        return ()

    def add(self, frame: Frame, params: Any, gbuffer: Mapping[str, str]) -> dict[str, str]:
        """Add this effect's passes; the buffers made, by name (``ao_raw`` at least)."""
        raise NotImplementedError

    def add_blur(self, frame: Frame, params: Any, buffers: Mapping[str, str]) -> str:
        """Add the passes that make ``ao`` from this effect's ``ao_raw`` when its ``blur`` is on
        (`buffers`: the G-buffer's and this effect's); the resource written. Default: the
        shared depth-aware blur (effects/blur.py); an effect with a denoiser of its own (GTAO's)
        overrides this."""
        return frame.effect(Blur).add(frame, buffers["ao_raw"], buffers["depth"],
                                      depth_channel(buffers))
