"""AO at half resolution (``ao_resolution = half``): the G-buffer taken down to half size, the AO
effect run there, and its result brought back up with a depth-aware upsample.

As FidelityFX CACAO, Intel's ASSAO and HBAO+ do, the AO of a frame is computed on a quarter of
its pixels. Two passes, both added on behalf of the AO effect (its cost):

  * ``ao_downsample`` writes, at half size, what the AO effect reads (`downsample`): the linear
    depth (R32F) and the normal of the full-resolution pixel (2i, 2j) of each 2x2 block, a point
    sample, so every half-resolution texel is one real surface point with its own normal (an
    average of depths across a silhouette would be a point on no surface), and the half-size
    ``zbuffer`` the AO passes depth-test against (0 where there is geometry, 1 elsewhere, through
    gl_FragDepth);
  * ``ao_upsample`` (per AO buffer that a later pass or export reads) writes the full-size AO:
    for full pixel p the four half texels around it, at the positions of the pixels they
    sampled (2i, 2j), weighted bilinearly by those positions and by the similarity of their
    depth to p's, max(0, 1 - x²) with x = (d_i - d_p) / (TOLERANCE d_p): a relative depth test,
    as the shared blur's (effects/blur.py), without its exp2 per tap (four per pixel at full
    size were a third of the pass on llvmpipe). Where no tap is on p's surface (a
    one-pixel sliver, the far side of a silhouette), the tap of the nearest depth is taken
    ("nearest-depth upsampling"). A pixel whose block sampled it (even x and y) gets its own AO
    back exactly. Fetches: two textureGathers and the pixel's depth, only where there is
    geometry (depth-tested against the full ``zbuffer``).

The AO passes run at half size with the frame uniform block of that size (RenderContext
draws full-screen passes with the block of their target's size): pixel footprints, focal
length and the radius's footprint in pixels are all those of the half-size image.
"""

from __future__ import annotations

from collections.abc import Collection
from typing import Any

from kurv.effects.ao_common import AO_TEXTURE, at_scale
from kurv.effects.gbuffer import DEPTH, NORMAL, NORMAL_DEPTH, ZBUFFER, GBuffer, GBufferInput
from kurv.engine.render.effect import Effect
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.graph import PassContext
from kurv.engine.render.resources import TextureDesc
from kurv.engine.render.uniforms import set_uniforms

RESOLUTIONS = ("full", "half")
HALF = 0.5  # the scale of the AO's textures at half resolution
# Taps whose depth differs from the pixel's by more than this fraction of it do not count. The
# shared blur's default sharpness (effects/blur.py, 100 per relative depth) halves a tap's
# weight at 1 % and all but removes it at 3 %: the same range. Taps 2 pixels apart on a surface
# seen at 80 degrees differ by about 1 % at 1280x960.
TOLERANCE = 0.03


def half(desc: TextureDesc) -> TextureDesc:
    """`desc` at half the frame's size."""
    return at_scale(desc, HALF)


class HalfResolution(Effect):
    """The downsample and the depth-aware upsample of half-resolution AO."""

    name = "half_resolution"
    label = "Half-resolution AO"

    def downsample(self, frame: Frame, gbuffer: GBuffer,
                   inputs: Collection[GBufferInput]) -> GBuffer:
        """Add ``ao_downsample``: the half-size G-buffer the AO effect reads (`inputs`, names of
        effects/gbuffer.py INPUTS), as `GBufferPass.add` returns the full-size one."""
        writes: dict[str, TextureDesc] = {}
        defines: dict[str, Any] = {}
        normal = None
        if "normal_depth" in inputs or "normal" in inputs:  # the normal target as it is
            full_size = NORMAL_DEPTH if "normal_depth" in inputs else NORMAL
            normal = "normal_half"
            writes[normal] = half(full_size)
            defines["WRITE_NORMAL"] = 1
            defines["DEPTH_LOCATION"] = 1
        # The depth on its own (R32F) always: the upsample gathers it (also where the RGBA32F
        # normal holds it in w: a gather reads one channel, the first, in GLSL 3.30).
        writes["depth_half"] = half(DEPTH)
        writes["zbuffer_half"] = half(ZBUFFER)
        if normal is not None and gbuffer.depth_channel == "w":
            defines["DEPTH_IN_NORMAL"] = 1  # one fetch for both
            reads = {"u_normal": gbuffer.normal}
        else:
            reads = {"u_depth": gbuffer.depth}
            if normal is not None:
                reads["u_normal"] = gbuffer.normal
        program = self.program("ao_downsample.frag", DEPTH_CHANNEL=gbuffer.depth_channel,
                               **defines)

        def run(pc: PassContext) -> None:
            pc.framebuffer.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            pc.ctx.enable_only(pc.ctx.DEPTH_TEST)
            pc.ctx.depth_func = "1"  # always: gl_FragDepth: 0 on geometry, 1 on the background
            self.rc.draw_fullscreen(program, pc.size)
            pc.ctx.depth_func = "<"

        self.add_pass(frame, "ao_downsample", reads=reads, writes=writes, run=run,
                      program=program)
        return GBuffer("zbuffer_half", depth_target="depth_half", normal_target=normal)

    def upsample(self, frame: Frame, ao: str, half_gbuffer: GBuffer, gbuffer: GBuffer,
                 target: str) -> str:
        """Add ``ao_upsample`` (named after `target`): the half-size AO resource `ao` at full
        size in `target`, guided by the half-size and full-size depths."""
        program = self.program("ao_upsample.frag", DEPTH_CHANNEL=gbuffer.depth_channel)

        def run(pc: PassContext) -> None:
            set_uniforms(program, {"u_tolerance": TOLERANCE})
            self.draw_on_geometry(pc, program)

        self.add_pass(frame, f"upsample_{target}",
                      reads={"u_ao": ao, "u_half_depth": half_gbuffer.depth,
                             "u_depth": gbuffer.depth},
                      writes={target: AO_TEXTURE}, run=run, program=program,
                      depth_test=gbuffer.zbuffer)
        return target
