"""Temporal accumulation: any AO effect's ``ao_raw`` averaged over frames, as engines run the
sampling effects (XeGTAO, the GTAO paper and HBAO+ expect it, with the noise turned per frame).

An AO effect with ``accumulate`` on (effects/base.AOParams) gets this pass after its own: it
reads the effect's ``ao_raw``, the G-buffer's normal and depth and its ``motion`` vectors
(effects/gbuffer.py), and two history resources of the render graph (engine/render/history.py)
kept per AO effect: the accumulated (A, frames) and the (world normal, depth) they were made on.
What it writes is both this frame's AO (the new ``ao_raw``, which the blur or denoiser then
smooths as before) and next frame's history.

Per pixel (shaders/temporal.frag has the maths): the history is reprojected by the motion
vector (camera and skinned or morphed surfaces alike), each of its four bilinear taps is kept
only where the previous frame saw the same surface (depth and normal tests: a disoccluded pixel
takes the current value alone), clamped to the 3x3 range of the current A (``clamp``), and
blended with weight max(1 / frames, ``blend``) for the current frame. After a reset (a camera
cut, a new scene, a resize) the output is the current frame's A unchanged.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

from kurv.engine.params import param
from kurv.engine.render.effect import Effect
from kurv.engine.render.frame import Frame
from kurv.engine.render.graph import PassContext
from kurv.engine.render.resources import TextureDesc
from kurv.engine.render.uniforms import set_uniforms

HISTORY = TextureDesc(2, "f2")  # (A, frames accumulated)
GEOMETRY = TextureDesc(4, "f2")  # (world-space normal, linear depth) the history was made on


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
                                   "point was, as a fraction of its depth (plus one pixel's "
                                   "step on the slope), before the history counts as another "
                                   "surface")
    normal_tolerance: float = param(45.0, 0.0, 180.0, unit="degrees",
                                    doc="How far the previous normal may turn before the "
                                    "history counts as another surface")


def history_names(effect: str) -> tuple[str, str]:
    """The history resources of AO effect `effect`: its accumulated AO and its geometry (one
    pair per effect, so switching effects starts a fresh history)."""
    return f"{effect}_history", f"{effect}_history_geometry"


class TemporalAccumulation(Effect):
    """Accumulates an AO effect's ``ao_raw`` over frames (module docstring)."""

    name = "temporal"
    label = "Temporal accumulation"
    Params = TemporalParams

    def add(self, frame: Frame, effect: str, buffers: Mapping[str, str]) -> str:
        """Accumulate `buffers["ao_raw"]` of AO effect `effect`, guided by the G-buffer's
        ``normal`` and ``motion``; the resource holding the result (A in its x)."""
        p = frame.params(self)
        ao_history, geometry = history_names(effect)
        prev_ao = frame.graph.add_history(ao_history, HISTORY)
        prev_geometry = frame.graph.add_history(geometry, GEOMETRY)
        program = self.program("temporal.frag", p)
        reads = {"u_ao": buffers["ao_raw"], "u_normal": buffers["normal"],
                 "u_motion": buffers["motion"], "u_history": prev_ao,
                 "u_history_geometry": prev_geometry}
        normal_cos = math.cos(math.radians(p.normal_tolerance))

        def run(pc: PassContext) -> None:
            valid = pc.history_valid[ao_history] and pc.history_valid[geometry]
            set_uniforms(program, {"u_history_valid": float(valid), "u_blend": p.blend,
                                   "u_depth_tolerance": p.depth_tolerance,
                                   "u_normal_cos": normal_cos})
            self.draw_on_geometry(pc, program)

        self.add_pass(frame, "temporal", reads=reads,
                      writes={ao_history: HISTORY, geometry: GEOMETRY}, run=run,
                      program=program, depth_test=buffers["zbuffer"])
        return ao_history
