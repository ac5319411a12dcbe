"""GTAO: the ground-truth-based AO of Jimenez, Wu, Pesce and Jarabo, "Practical Realtime
Strategies for Accurate Indirect Occlusion" (2016), as Intel's XeGTAO implements it, with its
edge-aware denoiser, and the visibility-bitmask variant of Therrien, Levesque and Gilet, "Screen
Space Indirect Lighting with Visibility Bitmask" (2023).

Per pixel, `slices` half-turns of the screen (angles π (i + ξ) / slices) each define a slice:
the plane through the eye and the pixel's point p along that screen line. In each slice, `steps`
depth samples per side (XeGTAO's quadratic spacing, jittered along an R1 sequence) find the
highest horizon within the radius on both sides, each sample's horizon cosine blended towards the
tangent plane's by a linear falloff over the last `falloff` part of the radius. The visible arc
between the two horizons is integrated in closed form against the cosine to the normal
projected into the slice, and weighted by that projection's length: the cosine-weighted
visibility the ray-traced reference measures (docs/baselines.md has the formulas).

``mode = bitmask`` keeps the slices and the samples but replaces the two horizons by 32 sectors
per slice: each sample is a slab of depth `thickness` (a fraction of the radius) behind the
visible surface along its view ray, clipped to the radius, and marks the sectors it covers, so
thin occluders no longer hide everything behind them. The sectors are of equal cosine weight
(not equal angle, as in the paper), so the sector count is the same cosine-weighted integral as
the horizon mode's.

Noise: XeGTAO's spatio-temporal noise, the R2 sequence along a 64x64 Hilbert curve (a fixed
lookup tile; no random seed at all) at index hilbert(x, y) + 288 (frame mod 64), with the frame
index 0 unless ``accumulate`` is on (then 64 frames cover 64 different tiles: `frame_offset`).
The denoiser (`blur`) is XeGTAO's edge-aware 3x3 filter with diagonals, run `denoise_passes`
times (2, the 5x5 footprint XeGTAO's README describes for its spatial filter, by default):
edges come from the main pass (slope-adjusted depth differences against 1.1 % of the depth,
per side).

Where this differs from XeGTAO, it is to measure the same integral more exactly (details in
docs/baselines.md): each side marches to where the ball of radius R leaves the slice on the
screen; a sample on a texel centre (off the slice by up to half a texel) has its elevation
measured against the point's tangent plane (XeGTAO's cosine to the view vector self-occludes
slopes); the slice quadrature is normalised by the same slices' open-hemisphere integral, so
planes are open at any slice count; no depth MIP chain, full-float depths and maths.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from kurv.effects.ao_common import AO_TEXTURE, NoiseTexture, noise_frame, scaled_like
from kurv.effects.base import AOBuffers, AOEffect, AOParams
from kurv.effects.gbuffer import GBuffer, GBufferInput
from kurv.engine.params import param, when
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.graph import PassContext
from kurv.engine.render.resources import TextureDesc
from kurv.engine.render.uniforms import set_uniforms

MODES = ("horizon", "bitmask")
NORMAL_SOURCES = ("gbuffer", "depth")
EDGES = TextureDesc(4, "f1")  # per pixel the denoiser's weights towards left, right, top, bottom
HILBERT_LEVEL = 6  # XeGTAO's: a 2^6 = 64 pixel square noise tile
# The R2 sequence's step (Roberts 2018), 1 / g and 1 / g² for the plastic number g, and a third
# component 1 / g³ for the bitmask's sector-grid shift (not XeGTAO's: it has no bitmask).
R2 = (0.7548776662466927, 0.5698402909980532, 0.4301597090019467)
# The bitmask's slab depth behind every sample, as a fraction of the radius (so that it follows
# the model's units; chosen on the quality suite's tuning set, docs/baselines.md).
THICKNESS = 0.3
BETA = 1.2  # XeGTAO's DenoiseBlurBeta: the centre tap's weight in the last denoise pass
# XeGTAO's SpatioTemporalNoise: the Hilbert index advances by 288 per frame, 64 frames a cycle.
TEMPORAL_STEP = 288
TEMPORAL_FRAMES = 64


@dataclass(frozen=True)
class GTAOParams(AOParams):
    """Parameters of `GTAO` (XeGTAO's defaults, auto-tuned by Intel against a cosine-weighted,
    radius-bounded ray-traced reference like kurv's); ``blur`` runs XeGTAO's denoiser."""

    # Denoised by default, as XeGTAO is used (raw, its spatial noise shows); `kurv compare` and
    # `kurv profile` turn it off unless asked (tools/variants.py blur_default).
    blur: bool = param(True, doc="Follow with XeGTAO's edge-aware denoiser (denoise_passes 3x3 "
                       "passes; not the shared blur); off gives the raw estimator")
    mode: str = param("horizon", choices=MODES, define="MODE",
                      doc="horizon: GTAO's two horizons per slice; bitmask: 32 sectors per "
                      "slice marked by samples of an assumed thickness (Therrien et al. 2023)")
    normals: str = param("gbuffer", choices=NORMAL_SOURCES, define="NORMALS",
                         doc="gbuffer: the G-buffer's (interpolated) normals; depth: XeGTAO's "
                         "normals from the depths of the four neighbours (the geometric normal)")
    slices: int = param(3, 1, 16, define="SLICES",
                        doc="Slices (screen directions over a half turn) per pixel")
    steps: int = param(3, 1, 32, define="STEPS",
                       doc="Depth samples on each side of each slice")
    radius_multiplier: float = param(1.457, 0.3, 3.0,
                                     doc="XeGTAO's multiplier of the radius the samples reach; "
                                     "with the falloff the ramp is centred near the radius")
    falloff: float = param(0.615, 0.0, 1.0,
                           doc="Part of the multiplied radius over which a sample's weight falls "
                           "linearly to 0 (0: a hard cut at the multiplied radius)")
    thin_occluder_compensation: float = param(
        0.0, 0.0, 0.7, applies=when(mode="horizon"),
        doc="XeGTAO's thickness heuristic: stretches the depth part of a sample's falloff "
        "distance by 1 + this, so samples in front of the point fade sooner (horizon mode)")
    thickness: float = param(THICKNESS, 1e-4, 100.0, unit="radii",
                             applies=when(mode="bitmask"),
                             doc="Assumed thickness behind the visible surface of every "
                             "sample (bitmask mode)")
    power: float = param(2.2, 0.1, 8.0,
                         doc="XeGTAO's final value power: visibility becomes visibility^power "
                         "(1 keeps the estimator)")
    denoise_passes: int = param(2, 1, 3, applies=when(blur=True),
                                doc="Passes of the edge-aware 3x3 denoiser when blur is on "
                                "(XeGTAO's sharp 1, medium 2, soft 3)")


def hilbert_index(x: np.ndarray, y: np.ndarray, level: int = HILBERT_LEVEL) -> np.ndarray:
    """Index along the Hilbert curve of order `level` of the cells (x, y) of its square.

    The classic xy-to-distance walk (quadrant by quadrant, from the largest): each level adds
    the quadrant's offset (0, 1, 2, 3 in curve order, times the quadrant's area) and reflects
    or transposes the coordinates into that quadrant's frame.
    """
    x, y = np.array(x, dtype=np.int64), np.array(y, dtype=np.int64)
    side = 1 << level
    index = np.zeros(np.broadcast(x, y).shape, dtype=np.int64)
    half = side // 2
    while half > 0:
        rx = (x & half) > 0
        ry = (y & half) > 0
        index += half * half * ((3 * rx) ^ ry)
        flip = ~ry & rx
        x, y = np.where(flip, side - 1 - x, x), np.where(flip, side - 1 - y, y)
        x, y = np.where(~ry, y, x), np.where(~ry, x, y)  # transpose in the lower quadrants
        half //= 2
    return index


def noise_tile(level: int = HILBERT_LEVEL) -> np.ndarray:
    """XeGTAO's spatial noise: the R2 point of each pixel's Hilbert index, (slice, step) jitter,
    plus a third channel along the same curve (the bitmask's sector-grid shift).

    Returns:
        float32 (side, side, 3) in [0, 1), row y = texture row y (the shader reads texel
        (x mod side, y mod side)).
    """
    side = 1 << level
    y, x = np.mgrid[0:side, 0:side]
    i = hilbert_index(x, y, level)[..., None].astype(np.float64)
    return np.mod(0.5 + i * np.array(R2), 1.0).astype(np.float32)


def frame_offset(frame: int) -> tuple[float, float, float]:
    """What XeGTAO's frame index adds to every texel of the noise tile, modulo 1: the R2
    step times 288 (frame mod 64), computed in double precision ((0, 0, 0) for frame 0)."""
    index = TEMPORAL_STEP * (frame % TEMPORAL_FRAMES)
    return tuple(float(np.mod(index * r, 1.0)) for r in R2)  # type: ignore[return-value]


class GTAO(AOEffect[GTAOParams]):
    """Ground-truth-based AO (XeGTAO) or its visibility bitmask: writes ``ao_raw``; with blur
    on, its own denoiser writes ``ao``."""

    name = "gtao"
    label = "GTAO (ground-truth-based, XeGTAO)"
    # XeGTAO's quality levels (vaGTAO.hlsl): slices x steps per side; high is the default.
    presets = {"low": {"slices": 1, "steps": 2},
               "medium": {"slices": 2, "steps": 2},
               "high": {"slices": 3, "steps": 3},
               "ultra": {"slices": 9, "steps": 3}}

    def __init__(self, rc):
        super().__init__(rc)
        self.noise = NoiseTexture(noise_tile())

    def gbuffer_inputs(self, params: GTAOParams) -> tuple[GBufferInput, ...]:
        """Depth, and the normal unless it is rebuilt from the depths (``normals = depth``)."""
        return ("depth", "normal") if params.normals == "gbuffer" else ("depth",)

    def add(self, frame: Frame, params: GTAOParams,
            gbuffer: GBuffer) -> AOBuffers:
        p = params
        program = self.program("gtao.frag", p, WRITE_EDGES=int(p.blur),
                               DEPTH_CHANNEL=gbuffer.depth_channel)
        reads = {"u_depth": gbuffer.depth}
        if p.normals == "gbuffer":
            reads["u_normal"] = gbuffer.normal
        # the denoiser's edges, from the depths of the four neighbours
        writes = {"gtao_edges": scaled_like(EDGES, frame, gbuffer.zbuffer)} if p.blur else {}
        reach = p.world_radius * p.radius_multiplier  # XeGTAO's effect radius
        # falloff 0 is a hard cut: a ramp far narrower than any sample spacing
        inv_falloff = 1.0 / max(p.falloff * reach, 1e-6 * reach)
        offset = frame_offset(noise_frame(p, frame.frame_index))
        uniforms = {
            "u_reach": reach,
            "u_inv_falloff": inv_falloff,
            # the bitmask's hard radius: the middle of the horizon mode's falloff ramp
            "u_slab_radius": reach * (1.0 - 0.5 * p.falloff),
            "u_depth_stretch": 1.0 + p.thin_occluder_compensation,
            "u_thickness": p.thickness * p.world_radius,  # world units
            "u_power": p.power,
            "u_noise_offset": offset,
        }
        return self.add_ao_pass(frame, program, gbuffer, reads=reads, writes=writes,
                                textures={"u_noise": self.noise.texture},
                                uniforms=lambda pc: uniforms)

    def blur_inputs(self, params: GTAOParams) -> tuple[GBufferInput, ...]:
        """The denoiser reads the main pass's edges, nothing of the G-buffer."""
        return ()

    def add_blur(self, frame: Frame, params: GTAOParams, ao_raw: str, gbuffer: GBuffer) -> str:
        """XeGTAO's denoiser: `denoise_passes` edge-aware 3x3 passes from ``ao_raw`` to ``ao``;
        the intermediate ones weight the centre β / 5, the last β (XeGTAO_Denoise)."""
        program = self.program("gtao_denoise.frag")
        count = params.denoise_passes
        source = ao_raw
        for i in range(count):
            last = i == count - 1
            target = "ao" if last else f"gtao_denoised_{i + 1}"
            beta = BETA if last else BETA / 5.0

            def run(pc: PassContext, beta: float = beta) -> None:
                set_uniforms(program, {"u_beta": beta})
                self.draw_on_geometry(pc, program)

            self.add_pass(frame, f"gtao_denoise_{i + 1}",
                          reads={"u_ao": source, "u_edges": "gtao_edges"},
                          writes={target: scaled_like(AO_TEXTURE, frame, ao_raw)},
                          run=run, program=program,
                          depth_test=gbuffer.zbuffer)
            source = target
        return "ao"

    def release(self) -> None:
        self.noise.release()
