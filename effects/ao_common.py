"""What the AO effects share: the AO texture format, the ``radius`` (an effect's own, over the
frame's), ``power``, ``blur`` and ``normal_map`` declarations, and the 4x4 rotation-noise
tile.

The noise tile follows the 4x4 rotation texture of Chapman's SSAO tutorial, LearnOpenGL and
gl_ssao, with two fixes of common copies: the rotations are unit vectors spread evenly over the
whole circle (stratified, so the tile is centred: no octant bias), and the tile repeats over the
real viewport (the shader divides the pixel coordinate by the tile size; no hard-coded screen
size). Values come from a fixed seed, so images are reproducible.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING, Any

import moderngl
import numpy as np

from kurv.engine.params import Applies, param
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.resources import TextureDesc

if TYPE_CHECKING:
    from kurv.effects.gbuffer import GBuffer

AO_TEXTURE = TextureDesc(1, "f2")  # ao_raw, ao and the blur's intermediate: occlusion A
NOISE_TILE = 4  # the tile is NOISE_TILE x NOISE_TILE pixels (shaders use the same number)
def at_scale(desc: TextureDesc, scale: float) -> TextureDesc:
    """`desc` at `scale` of the frame's size."""
    return TextureDesc(desc.components, desc.dtype, scale, desc.depth, desc.filter)


def scaled_like(desc: TextureDesc, frame: Frame, resource: str) -> TextureDesc:
    """`desc` at the scale of `resource` (written by an earlier pass): an AO pass writes its
    targets at the size of the G-buffer it is handed, full or half (effects/half_resolution.py)."""
    return at_scale(desc, frame.graph.desc(resource).scale)


def ao_texture(frame: Frame, gbuffer: GBuffer) -> TextureDesc:
    """The AO texture at the size of the G-buffer `gbuffer` (its ``zbuffer`` says which)."""
    return scaled_like(AO_TEXTURE, frame, gbuffer.zbuffer)


def radius_param(applies: Applies | None = None) -> Any:
    """An AO effect's own ``radius``: unset (absent, None) by default, so the frame-level
    ``radius`` (effects/frame_settings.py) applies; a positive value, in world units, wins over
    it. One meaning for every effect and for the ray-traced reference."""
    return param(None, 0.0, None, lo_open=True, kind=float, unit="world units", applies=applies,
                 doc="AO radius of this effect: surfaces farther than this from the shaded point "
                 "do not occlude; unset (the default): the frame-level radius (--radius, the "
                 "scene file's radius)")

def accumulate_param() -> Any:
    """Every AO effect's ``accumulate`` switch: temporal accumulation (effects/temporal.py)
    after it, with its noise turned every frame."""
    return param(False, doc="Accumulate over frames (effects/temporal.py: reprojected by the "
                 "motion vectors, disocclusions rejected, clamped) with the noise turned every "
                 "frame, as engines run the sampling effects; off: every frame on its own")


def noise_frame(params: Any, frame_index: int) -> int:
    """The frame index an effect's noise turns by: the frame's own with ``accumulate`` on,
    else 0 (a frame on its own keeps the fixed noise: no flicker without accumulation)."""
    return frame_index if getattr(params, "accumulate", False) else 0


# Per-frame offsets of the noise (R1 / R2 sequences over the frame index, Roberts 2018): frame f
# adds f x these to the tile's values, modulo 1. XeGTAO's GTAO noise has its own (gtao.py).
R1 = 0.6180339887498949
R2 = (0.7548776662466927, 0.5698402909980532)


def frame_offsets(frame: int) -> tuple[float, float]:
    """The noise offsets in [0, 1) of frame `frame` (R2 point f; (0, 0) for frame 0)."""
    return (math.fmod(frame * R2[0], 1.0), math.fmod(frame * R2[1], 1.0))


def normal_map_param() -> Any:
    """Every AO effect's ``normal_map`` switch: which normal its passes read."""
    return param(
        False,
        doc="Read the normal-mapped normal (glTF normalTexture) instead of the interpolated "
        "vertex normal; off (the default), normal maps light the surface but do not occlude, "
        "as in the ray-traced reference, which sees the geometry")


def power_param() -> Any:
    """The ``power`` contrast control of the baselines (gl_ssao's intensity)."""
    return param(1.0, 0.1, 8.0,
                 doc="Contrast: A becomes 1 - (1 - A)^power (1 keeps the estimator)")


def blur_param(default: bool = False, applies: Applies | None = None) -> Any:
    """Every AO effect's ``blur`` switch (the frame recipe, effects/recipe.py, adds the blur)."""
    return param(
        default, applies=applies,
        doc="Follow with the shared depth-aware blur (blur_h, blur_v); off gives the raw "
        "estimator the paper compares against",
    )


def rotation_tile(seed: int, size: int = NOISE_TILE) -> np.ndarray:
    """The per-pixel random numbers of one noise tile.

    Each of the size x size texels holds (cos 2πu, sin 2πu, u, ξ). u and ξ are stratified: each
    of the size² equal strata of [0, 1) holds exactly one texel's value (in an order shuffled
    independently for u and ξ), so the rotations cover the circle evenly and the jitters cover
    [0, 1) evenly.

    Args:
        seed: the random seed (fixed per effect, so images are reproducible).
        size: the tile's side in pixels.

    Returns:
        float32 array of shape (size, size, 4), row 0 = the tile's first texture row.
    """
    rng = np.random.default_rng(seed)
    n = size * size
    u = (rng.permutation(n) + rng.random(n)) / n
    jitter = (rng.permutation(n) + rng.random(n)) / n
    angle = 2.0 * np.pi * u
    tile = np.stack([np.cos(angle), np.sin(angle), u, jitter], axis=-1)
    return tile.reshape(size, size, 4).astype(np.float32)


class NoiseTexture:
    """An effect-owned REPEAT, NEAREST float texture holding one noise tile (a `rotation_tile`,
    GTAO's Hilbert-R2 tile).

    Created on first use, in the context it is bound in; its effect frees it (`release`).

    Args:
        values: float32 (height, width, channels) with 1 to 4 channels, row 0 = the tile's
            first texture row.
    """

    def __init__(self, values: np.ndarray):
        self.values = np.ascontiguousarray(values, dtype=np.float32)
        self._texture: moderngl.Texture | None = None

    def texture(self, ctx: moderngl.Context) -> moderngl.Texture:
        """The tile's texture in `ctx` (made on first use); a pass's own texture, which the
        graph binds (``add_pass(textures={"u_noise": noise.texture})``)."""
        if self._texture is None:
            height, width, channels = self.values.shape
            tex = ctx.texture((width, height), channels, self.values.tobytes(), dtype="f4")
            tex.filter = (moderngl.NEAREST, moderngl.NEAREST)
            tex.repeat_x = tex.repeat_y = True
            self._texture = tex
        return self._texture

    def release(self) -> None:
        """Free the texture (it is made again on the next `bind`)."""
        if self._texture is not None:
            self._texture.release()
            self._texture = None

