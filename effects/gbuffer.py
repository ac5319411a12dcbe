"""The G-buffer pass: rasterises the scene into linear depth, view-space normal and albedo.

Outputs (docs/architecture.md conventions):
  * ``depth``: linear view depth d = -z_view in world units, R32F; 0 where there is no geometry.
  * ``normal``: view-space unit normal facing the camera in xyz and the linear depth again in w
    (0 on the background), RGBA32F: the curvature estimator gets both in one fetch. Full
    float because curvature is differentiated from it: half floats (11-bit mantissa) put a
    noise floor of about 2.4e-4 x focal length / depth under the curvature (5-30 % on a unit
    sphere at 320x240 to 1280x960).
  * ``albedo``: linear base colour (factor x texture x vertex colour), RGBA8.
  * glTF materials: alpha MASK fragments below the cutoff are discarded (no target sees them),
    single-sided batches are back-face culled, and a normal texture perturbs ``normal`` (the
    NORMAL_MAP variant, for the batches that have one).
  * ``zbuffer``: the hardware depth attachment.

The ``surface`` extra (`surface_extra`): the glTF material's emissive colour and baked
occlusion (its occlusionTexture), written when the frame shows or lights with them.

Extra outputs: an AO effect may ask the pass to write more targets while it rasterises
(`AOEffect.gbuffer_extras`), each a `GBufferExtra`: a resource name, its descriptor and the
defines of the shaders/gbuffer.frag variant that writes it (fragment outputs after the three
colour targets, in the order asked). Without extras the pass is the plain variant.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

from kurv.engine.render.effect import Effect
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.gpu_scene import MaterialVariant
from kurv.engine.render.graph import PassContext
from kurv.engine.render.resources import TextureDesc

DEPTH = TextureDesc(1, "f4")
SURFACE = TextureDesc(4, "f2")  # glTF emissive RGB (linear, may exceed 1) and baked occlusion
NORMAL = TextureDesc(4, "f4")
ALBEDO = TextureDesc(4, "f1")
ZBUFFER = TextureDesc(depth=True)
PLAIN = MaterialVariant()


@dataclass(frozen=True)
class GBufferExtra:
    """An extra target of the G-buffer pass: what it is called and looks like, and the
    defines of the gbuffer.frag variant that writes it."""

    name: str
    desc: TextureDesc
    defines: dict[str, Any] = field(default_factory=dict)


def surface_extra(location: int) -> GBufferExtra:
    """The ``surface`` target at fragment output `location` (after the other extras)."""
    return GBufferExtra("surface", SURFACE, {"WRITE_SURFACE": 1, "SURFACE_LOCATION": location})


class GBuffer(Effect):
    """Draws the scene's batches into the G-buffer targets."""

    name = "gbuffer"
    label = "G-buffer"

    def add(self, frame: Frame, extras: Sequence[GBufferExtra] = ()) -> dict[str, str]:
        """Add the G-buffer pass; its resources by name (depth, normal, albedo, zbuffer and
        the extras)."""
        writes = {"depth": DEPTH, "normal": NORMAL, "albedo": ALBEDO}
        defines: dict[str, Any] = {}
        for extra in extras:
            writes[extra.name] = extra.desc
            defines.update(extra.defines)
        writes["zbuffer"] = ZBUFFER
        program = self.program("gbuffer.frag", vertex="gbuffer.vert", **defines)
        scene = frame.scene

        def program_for(variant: MaterialVariant) -> Any:
            """The variant for a batch's material (normal map, alpha mask, mirrored repeat):
            plain materials get the plain program, cached by the shader library."""
            if variant == PLAIN:
                return program
            return self.program("gbuffer.frag", vertex="gbuffer.vert", **defines,
                                **variant.defines())

        def run(pc: PassContext) -> None:
            pc.framebuffer.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            pc.ctx.enable_only(pc.ctx.DEPTH_TEST)
            if scene is not None:
                scene.draw(program_for, "u_base_color")

        self.add_pass(frame, "gbuffer", writes=writes, run=run, program=program)
        return {name: name for name in writes}
