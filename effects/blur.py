"""The shared depth-aware blur: ``ao_raw`` -> ``ao`` in two separable passes, blur_h and blur_v.

A cross-bilateral filter in the style of gl_ssao's HBAO blur (NVIDIA): tap weights
exp2(-r² / (2σ²) - (sharpness Δd / d)²) with σ = radius / 2, where Δd is the difference of
linear depth to the centre pixel. gl_ssao scales Δd by a sharpness in 1/world units; here it is
divided by the centre depth, so one sharpness keeps edges at every scene scale and distance.
Background pixels (depth 0) take no part and stay 0.

Any AO effect uses it through its ``blur`` parameter (effects/base.AOParams): when on, the frame
recipe (effects/recipe.py) adds this effect, which reads ``ao_raw`` and ``depth`` and writes
``ao``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from kurv.effects.ao_common import AO_TEXTURE, scaled_like
from kurv.engine.params import param
from kurv.engine.render.effect import Effect
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.graph import PassContext
from kurv.engine.render.uniforms import set_uniforms

INTERMEDIATE = "ao_blur_h"  # the horizontally blurred AO, read by blur_v


@dataclass(frozen=True)
class BlurParams:
    """Parameters of `Blur`."""

    radius: int = param(3, 1, 8, unit="px", define="BLUR_RADIUS",
                        doc="Taps on each side of the centre in each pass; Gaussian σ = radius / 2")
    sharpness: float = param(100.0, 0.0, 10000.0, unit="1 / relative depth",
                             doc="Edge sharpness: a tap at relative depth difference Δd / d gets "
                             "the extra weight exp2(-(sharpness Δd / d)²); 0 blurs across edges")


class Blur(Effect[BlurParams]):
    """Separable cross-bilateral blur of ``ao_raw`` into ``ao``."""

    name = "blur"
    label = "Depth-aware blur"

    def add(self, frame: Frame, ao_raw: str, depth: str, depth_channel: str = "r") -> str:
        """Blur `ao_raw` guided by `depth` (resource names; the depth in its `depth_channel`,
        effects/gbuffer.py); the blurred resource, ``ao``."""
        params = frame.params(self)
        program = self.program("blur.frag", params, DEPTH_CHANNEL=depth_channel)
        passes = (("blur_h", ao_raw, INTERMEDIATE, (1, 0)),
                  ("blur_v", INTERMEDIATE, "ao", (0, 1)))
        for name, source, target, axis in passes:
            self.add_pass(frame, name, reads={"u_ao": source, "u_depth": depth},
                          writes={target: scaled_like(AO_TEXTURE, frame, ao_raw)},
                          run=self._runner(program, axis, params.sharpness), program=program)
        return "ao"

    def _runner(self, program: Any, axis: tuple[int, int], sharpness: float):
        def run(pc: PassContext) -> None:
            set_uniforms(program, {"u_axis": axis, "u_sharpness": sharpness})
            self.rc.draw_fullscreen(program, pc.size)

        return run
