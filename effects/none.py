"""No AO: the AO effect that writes A = 0 everywhere, so a frame without AO has the same shape
as every other (the composite, the views and the exports never ask whether AO ran)."""

from __future__ import annotations

from dataclasses import dataclass

from kurv.effects.ao_common import AO_TEXTURE, blur_param, radius_param
from kurv.effects.base import AOBuffers, AOEffect, AOParams
from kurv.effects.gbuffer import GBuffer, GBufferInput
from kurv.engine.params import never
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.graph import PassContext


@dataclass(frozen=True)
class NoAOParams(AOParams):
    """Every AO effect's radius and blur, which no AO has no use for: kept so that a frame
    without AO has the same shape, declared as never applying (not listed, not offered)."""

    radius: float = radius_param(applies=never("no AO: nothing reaches"))
    blur: bool = blur_param(applies=never("no AO: nothing to blur"))


class NoAO(AOEffect[NoAOParams]):
    """Clears ``ao_raw`` to 0 (fully open)."""

    name = "none"
    label = "No AO"

    def gbuffer_inputs(self, params: NoAOParams) -> tuple[GBufferInput, ...]:
        return ()

    def add(self, frame: Frame, params: NoAOParams, gbuffer: GBuffer) -> AOBuffers:
        def run(pc: PassContext) -> None:
            pc.framebuffer.clear(0.0, 0.0, 0.0, 0.0)

        self.add_pass(frame, "no_ao", writes={"ao_raw": AO_TEXTURE}, run=run)
        return AOBuffers("ao_raw")
