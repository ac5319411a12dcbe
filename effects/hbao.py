"""HBAO: the horizon-based ambient occlusion of Bavoil, Sainz and Dimitrov (SIGGRAPH 2008).

Per pixel, `directions` screen-space directions (turned by a per-pixel angle from the 4x4 noise
tile) each march `steps` jittered depth-buffer samples out to the projected `radius`, tracking
the highest horizon elevation h above the tangent elevation t (raised by the `bias` angle). Each
rise of the horizon adds W(r) (sin h_new - sin h_old), with W(r) = 1 - r²/R² at the sample's
distance r (or W = 1 with `attenuation` off, when the sum is the horizon integral sin h - sin t
itself); A is the mean over the directions. This is the 2008 horizon integrator, not the
HBAO+ / gl_ssao estimator that sums clamped N.V terms.

Where this differs from the 2008 sample code, it is to measure the same integral more exactly:
angles are measured from the plane perpendicular to the pixel's view vector V (the paper's
zenith) inside each direction's slice (the plane through the eye that projects onto the screen
line), where the paper and its code take V to be the eye-space z axis, true at the image centre;
each march ends where the ball of radius R around the point leaves the slice on the screen
instead of at R f / z pixels (the same for small R / z); and each sample is measured against the
tangent elevation below it, taken from the G-buffer normal, as the sample code's high-quality path
does with tangents rebuilt from depth differences. Planes of any slope are then exactly open,
and the inside of a sphere seen from its centre gives r / (2ρ) up to the step discretisation.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from kurv.effects.ao_common import (
    NoiseTexture,
    blur_param,
    frame_offsets,
    noise_frame,
    power_param,
    rotation_tile,
)
from kurv.effects.base import AOBuffers, AOEffect, AOParams
from kurv.effects.gbuffer import GBuffer
from kurv.engine.params import param
from kurv.engine.render.frame_declaration import Frame

NOISE_SEED = 8  # fixed: images are reproducible


@dataclass(frozen=True)
class HBAOParams(AOParams):
    """Parameters of `HBAO`."""

    # Blurred by default, as it is used: the raw estimator shows its 4x4 noise tile. `kurv
    # compare` and `kurv profile` turn the blur off unless asked (the paper's setup).
    blur: bool = blur_param(True)

    directions: int = param(8, 2, 32, define="DIRECTIONS",
                            doc="Screen-space directions per pixel, evenly spaced over the circle")
    steps: int = param(4, 1, 32, define="STEPS", doc="Depth samples marched along each direction")
    bias: float = param(10.0, 0.0, 60.0, unit="degrees",
                        doc="Tangent bias angle added to the tangent elevation t (hides "
                        "tessellation)")
    attenuation: bool = param(True, doc="Weight each horizon rise by W(r) = 1 - r²/R²; off gives "
                              "the plain horizon integral sin h - sin t")
    power: float = power_param()


class HBAO(AOEffect[HBAOParams]):
    """Horizon-based AO (2008): writes ``ao_raw``."""

    name = "hbao"
    label = "HBAO (horizon-based, 2008)"
    presets = {"8x4": {"directions": 8, "steps": 4},
               "4x4": {"directions": 4, "steps": 4}}  # 16 taps, as many as SSAO-16

    def __init__(self, rc):
        super().__init__(rc)
        self.noise = NoiseTexture(rotation_tile(NOISE_SEED))

    def add(self, frame: Frame, params: HBAOParams,
            gbuffer: GBuffer) -> AOBuffers:
        p = params
        bias = math.radians(p.bias)
        offsets = frame_offsets(noise_frame(p, frame.frame_index))  # (0, 0) without accumulation
        uniforms = {"u_radius": p.world_radius, "u_bias": (math.cos(bias), math.sin(bias)),
                    "u_attenuation": float(p.attenuation), "u_power": p.power,
                    "u_noise_offset": offsets}
        program = self.program("hbao.frag", p, DEPTH_CHANNEL=gbuffer.depth_channel)
        return self.add_ao_pass(frame, program, gbuffer,
                                textures={"u_noise": self.noise.texture},
                                uniforms=lambda pc: uniforms)

    def release(self) -> None:
        self.noise.release()
