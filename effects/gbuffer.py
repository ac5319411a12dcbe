"""The G-buffer pass: rasterises the scene into linear depth, view-space normal and albedo.

Outputs (DESIGN.md conventions):
  * ``depth``: linear view depth d = -z_view in world units, R32F; 0 where there is no geometry.
  * ``normal``: view-space unit normal facing the camera in xyz and the linear depth again in w
    (0 on the background), RGBA32F: the curvature estimator gets both in one fetch. Full
    float because curvature is differentiated from it: half floats (11-bit mantissa) put a
    noise floor of about 2.4e-4 x focal length / depth under the curvature (5-30 % on a unit
    sphere at 320x240 to 1280x960).
  * ``albedo``: linear base colour (factor x texture x vertex colour), RGBA8.
  * ``zbuffer``: the hardware depth attachment.

Optional outputs (`GBuffer.optional_outputs`), written only when the frame's AO effect asks for
them (`Effect.gbuffer_outputs`), each by a shader variant of its own, so the plain G-buffer pass
is unchanged:
  * ``curvature``: principal curvatures (RG32F, as effects/curvature.py's), from the screen-space
    derivatives of each fragment's interpolated view position and normal (no neighbour fetches;
    shaders/gbuffer.frag). The curvature-AO ``gbuffer`` pipeline reads it.
"""

from __future__ import annotations

from typing import Any, ClassVar

from kurv.effects.base import Effect
from kurv.effects.curvature import CURVATURE, CURVATURE_DEFINES
from kurv.engine.render.frame import Frame
from kurv.engine.render.graph import GraphError
from kurv.engine.render.resources import TextureDesc

DEPTH = TextureDesc(1, "f4")
NORMAL = TextureDesc(4, "f4")
ALBEDO = TextureDesc(4, "f1")
ZBUFFER = TextureDesc(depth=True)


class GBuffer(Effect):
    """Draws the scene's batches into the G-buffer targets."""

    name = "gbuffer"
    label = "G-buffer"
    provides = ("depth", "normal", "albedo", "zbuffer")
    # Resource -> (descriptor, shader defines). The fragment output locations follow the
    # colour targets (depth, normal, albedo, then these in this order).
    optional_outputs: ClassVar[dict[str, tuple[TextureDesc, dict[str, Any]]]] = {
        "curvature": (CURVATURE, {"WRITE_CURVATURE": 1, **CURVATURE_DEFINES}),
    }

    def build(self, frame: Frame) -> str:
        wanted = frame.gbuffer_outputs()
        unknown = sorted(set(wanted) - set(self.optional_outputs))
        if unknown:
            raise GraphError(f"the G-buffer cannot write {', '.join(unknown)} (it can write "
                             f"{', '.join(self.optional_outputs)})")
        writes = {"depth": DEPTH, "normal": NORMAL, "albedo": ALBEDO, "zbuffer": ZBUFFER}
        defines: dict[str, Any] = {}
        for name, (desc, variant) in self.optional_outputs.items():
            if name in wanted:
                writes[name] = desc
                defines.update(variant)
        program = self.rc.shaders.program("gbuffer.frag", "gbuffer.vert", defines)
        scene = frame.scene

        def run(pc):
            pc.framebuffer.clear(0.0, 0.0, 0.0, 0.0, depth=1.0)
            pc.ctx.enable_only(pc.ctx.DEPTH_TEST)
            if scene is not None:
                scene.draw(program, "u_base_color")

        frame.graph.add_pass("gbuffer", writes=writes, run=run, program=program)
        return "depth"
