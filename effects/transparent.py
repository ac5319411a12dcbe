"""glTF alpha BLEND surfaces, drawn after the opaque ones into their own target.

The G-buffer holds one surface per pixel, so blended surfaces are not in it: they neither cast
nor receive AO, and the debug views do not show them. This pass draws them after the G-buffer,
depth-tested (not written) against its ``zbuffer``, their triangles sorted back to front every
frame (engine/render/gpu_scene.py, `GpuScene.draw_blended`), lit like the composite's surfaces
without the AO term: albedo x (ambient + key x max(0, n.l)). It writes premultiplied colour
and coverage, combined with the "over" operator (src 1, dst 1 - alpha); the composite then puts
them over the lit opaque image: c = c x (1 - a) + rgb.
"""

from __future__ import annotations

import moderngl

from kurv.effects.composite import CompositeParams, key_light
from kurv.effects.gbuffer import GBuffer
from kurv.engine.render.effect import Effect
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.graph import PassContext
from kurv.engine.render.resources import TextureDesc

TRANSPARENT = TextureDesc(4, "f2")  # premultiplied linear RGB and coverage


class Transparent(Effect):
    """Draws the scene's alpha BLEND batches over nothing, for the composite to lay on top."""

    name = "transparent"
    label = "Transparent (glTF BLEND)"

    def add(self, frame: Frame, gbuffer: GBuffer, lighting: CompositeParams) -> str:
        """Add the pass; `lighting` is the composite's parameters (ambient, key, light)."""
        program = self.program("transparent.frag", vertex="gbuffer.vert", ALL_OUTPUTS=1)
        scene, camera = frame.scene, frame.camera

        def run(pc: PassContext) -> None:
            pc.framebuffer.clear(0.0, 0.0, 0.0, 0.0)  # the depth is the G-buffer's: kept
            pc.ctx.depth_func = "<"  # geometry in front of the opaque surfaces
            pc.ctx.enable(moderngl.BLEND)
            pc.ctx.blend_func = moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA
            for uniform, value in (("u_light_dir", key_light(lighting)),
                                   ("u_ambient", lighting.ambient), ("u_key", lighting.key)):
                if uniform in program:
                    program[uniform] = value
            scene.draw_blended(program, "u_base_color", camera.eye)
            pc.ctx.disable(moderngl.BLEND)
            pc.ctx.blend_func = moderngl.DEFAULT_BLENDING

        self.add_pass(frame, "transparent", writes={"transparent": TRANSPARENT}, run=run,
                      program=program, depth_test=gbuffer.zbuffer)
        return "transparent"
