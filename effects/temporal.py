"""Temporal accumulation: any AO effect's ``ao_raw`` averaged over frames, as engines run the
sampling effects (XeGTAO, the GTAO paper and HBAO+ expect it, with the noise turned per frame).

An AO effect with ``accumulate`` on (effects/base.AOParams) gets this pass after its own: it
reads the effect's ``ao_raw``, the G-buffer's depth, the motion vectors and one
history resource of the render graph (engine/render/history.py) kept per AO effect: the
accumulated (A, frames) and the linear depth it was made at. What it writes is both this
frame's AO (the new ``ao_raw``, which the blur or denoiser then smooths as before) and next
frame's history.

The motion: in an animated scene the G-buffer's ``motion`` vectors (effects/gbuffer.py; camera
and skinned or morphed surfaces alike); in a static one, as engines do for static geometry,
the camera's motion computed in this pass from the depth and the previous view-projection, so
the G-buffer draws no extra target (the ``MOTION_FROM_DEPTH`` variant).

Per pixel (shaders/temporal.frag has the maths): the history is reprojected and read through
the bilinear filter, and kept only where the previous frame saw the same surface (a depth test
with a slope allowance on the filtered depth: a disoccluded pixel takes the current value
alone), clamped to the range of
the current A over the 3x3 pixels around it (``clamp``), and blended with weight
max(1 / frames, ``blend``) for the current frame. After a reset (a camera cut, a new scene, a
resize) the output is the current frame's A unchanged.
"""

from __future__ import annotations

from dataclasses import dataclass

from kurv.effects.gbuffer import MOTION_EXTRA, GBuffer
from kurv.engine.params import param
from kurv.engine.render.effect import Effect
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.graph import PassContext
from kurv.engine.render.resources import TextureDesc
from kurv.engine.render.uniforms import set_uniforms

# (A, frames accumulated, the linear depth it was made at, 0), read through the bilinear filter
HISTORY = TextureDesc(4, "f2", filter="linear")


@dataclass(frozen=True)
class TemporalParams:
    """Parameters of `TemporalAccumulation` (shared by every AO effect that accumulates)."""

    blend: float = param(0.1, 0.01, 1.0,
                         doc="The current frame's weight once the history holds 1 / blend "
                         "frames (an exponential moving average; the plain mean before)")
    clamp: bool = param(True, define="CLAMP",
                        doc="Clamp the history to the range of the current AO over the 3x3 "
                        "neighbourhood (bounds ghosting; off: the history is trusted)")
    depth_tolerance: float = param(0.01, 0.0, 1.0, unit="x depth",
                                   doc="How far the previous depth may differ from where the "
                                   "point was, as a fraction of its depth (plus 1.5 x one "
                                   "pixel's depth change there), before the history counts "
                                   "as another surface")


def history_name(effect: str) -> str:
    """The history resource of AO effect `effect` (one per effect, so switching effects starts
    a fresh history)."""
    return f"{effect}_history"


class TemporalAccumulation(Effect[TemporalParams]):
    """Accumulates an AO effect's ``ao_raw`` over frames (module docstring)."""

    name = "temporal"
    label = "Temporal accumulation"

    def add(self, frame: Frame, effect: str, ao_raw: str, gbuffer: GBuffer) -> str:
        """Accumulate `ao_raw` (a resource) of AO effect `effect`, guided by `gbuffer`'s
        ``depth`` and its ``motion`` when it wrote one (else the camera's motion from the
        depth); the resource holding the result (A in its x)."""
        p = frame.params(self)
        name = history_name(effect)
        previous = frame.graph.add_history(name, HISTORY)
        from_depth = not gbuffer.has(MOTION_EXTRA)
        program = self.program("temporal.frag", p, MOTION_FROM_DEPTH=int(from_depth),
                               DEPTH_CHANNEL=gbuffer.depth_channel)
        reads = {"u_ao": ao_raw, "u_depth": gbuffer.depth,
                 "u_history": previous}
        if not from_depth:
            reads["u_motion"] = gbuffer.extra(MOTION_EXTRA)

        def run(pc: PassContext) -> None:
            set_uniforms(program, {"u_history_valid": float(pc.history_valid[name]),
                                   "u_blend": p.blend, "u_depth_tolerance": p.depth_tolerance})
            self.draw_on_geometry(pc, program)

        self.add_pass(frame, "temporal", reads=reads, writes={name: HISTORY}, run=run,
                      program=program, depth_test=gbuffer.zbuffer)
        return name
