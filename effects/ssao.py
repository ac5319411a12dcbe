"""SSAO: the normal-oriented hemisphere kernel of Chapman's SSAO tutorial and LearnOpenGL.

The paper's baseline, "SSAO (16 rays sampling with no blur)". Per pixel, `samples` points of a
hemisphere kernel around the view-space normal (packed toward the centre), turned about the
normal by a 4x4 rotation-noise tile, are tested against the depth buffer: the occlusion A is the
fraction of points that lie inside the depth-buffer "solid" (behind the visible surface) where
the range check passes. What that measures is described in docs/baselines.md.

Differences from the references, none of which weakens the algorithm:
  * lean maths: view positions from the linear depth, projection with two coefficients (no mat4
    products per sample);
  * the tangent frame is an orthonormal basis of the normal turned by the tile's angle
    (Gram-Schmidt on a random vector, as LearnOpenGL does it, degenerates when the vector is
    parallel to the normal);
  * each point is tested on the ray through the centre of the texel it falls in, within its
    plane parallel to the tangent plane: exact on planes of any slope, where comparing a
    texel-centre depth with an off-centre point self-occludes tilted floors;
  * Chapman's hard range check (depth difference below the radius), not LearnOpenGL's
    smoothstep, which lets occluders up to several radii nearer darken the far side of every
    silhouette;
  * points off the screen or behind the eye count as open instead of reading clamped depths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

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
from kurv.engine.render.uniforms import write_uniform

KERNEL_SEED = 16  # fixed: images are reproducible
NOISE_SEED = 4


@dataclass(frozen=True)
class SSAOParams(AOParams):
    """Parameters of `SSAO`."""

    # Blurred by default, as it is used: the raw estimator shows its 4x4 noise tile. `kurv
    # compare` and `kurv profile` turn the blur off unless asked (the paper's setup).
    blur: bool = blur_param(True)

    samples: int = param(16, 4, 64, define="SAMPLES",
                         doc="Kernel points per pixel (the paper's baseline uses 16)")
    bias: float = param(0.0025, 0.0, 1.0, unit="x radius",
                        doc="How far behind the visible surface a kernel point must lie to count "
                        "as occluded, as a fraction of the radius (so that it scales with the "
                        "scene, as the radius does)")
    power: float = power_param()


def hemisphere_kernel(samples: int, seed: int = KERNEL_SEED) -> np.ndarray:
    """The tangent-space kernel of Chapman's tutorial and LearnOpenGL.

    Point i is a random direction of the +z hemisphere (a uniform point of the box
    [-1, 1] x [-1, 1] x [0, 1], normalised) times a uniform length in [0, 1), times
    lerp(0.1, 1, (i / samples)²), which packs the points toward the centre.

    Returns:
        float32 array (samples, 3), every point within the unit half-ball z >= 0.
    """
    rng = np.random.default_rng(seed)
    points = rng.uniform((-1.0, -1.0, 0.0), (1.0, 1.0, 1.0), size=(samples, 3))
    points /= np.linalg.norm(points, axis=1, keepdims=True)
    points *= rng.random((samples, 1))
    t = (np.arange(samples) / samples) ** 2
    points *= (0.1 + 0.9 * t)[:, None]
    return points.astype(np.float32)


class SSAO(AOEffect[SSAOParams]):
    """Chapman / LearnOpenGL SSAO: writes ``ao_raw``."""

    name = "ssao"
    label = "SSAO (hemisphere kernel)"

    def __init__(self, rc):
        super().__init__(rc)
        self.noise = NoiseTexture(rotation_tile(NOISE_SEED))
        self._has_kernel: set[int] = set()  # programs (by GL name) whose kernel is uploaded

    def add(self, frame: Frame, params: SSAOParams,
            gbuffer: GBuffer) -> AOBuffers:
        p = params
        program = self.program("ssao.frag", p, DEPTH_CHANNEL=gbuffer.depth_channel)
        if program.glo not in self._has_kernel:  # one variant per sample count, written once
            write_uniform(program, "u_kernel", hemisphere_kernel(p.samples).tobytes())
            self._has_kernel.add(program.glo)
        # With accumulation, the tile's rotations turn by 2π x the frame's R2 offset.
        turn = 2.0 * np.pi * frame_offsets(noise_frame(p, frame.frame_index))[0]
        r = p.world_radius
        uniforms = {"u_radius": r, "u_bias": p.bias * r,  # world units
                    "u_power": p.power,
                    "u_frame_turn": (float(np.cos(turn)), float(np.sin(turn)))}
        return self.add_ao_pass(frame, program, gbuffer, textures={"u_noise": self.noise.texture},
                                uniforms=lambda pc: uniforms)

    def release(self) -> None:
        self.noise.release()
