"""The curvature pass: principal curvatures per pixel, estimated in screen space.

Provides ``curvature`` (RG32F: k_max, k_min in 1/world units, positive = concave, k_max >= k_min)
from the G-buffer's ``depth`` and ``normal``: the 2x2 shape operator from finite differences of
view positions and normals in the tangent frame, symmetrised, and its eigenvalues
(shaders/lib/curvature.glsl; docs/curvature-ao.md). The frame builds it only when something reads
``curvature``: curvature AO's two-pass pipeline, the curvature view or ``--aov curvature=...``.

The background is (0, 0). A pixel with no neighbour on its own surface along some screen axis
(a one-pixel sliver between depth discontinuities, a surface seen edge-on) has no estimate and
holds `NO_CURVATURE` in both channels: a value no surface has and which every AO mode reads as
open. Mask it with ``curvature[..., 0] > NO_CURVATURE``.

The estimator is also run inside curvature AO's fused pass; `Curvature.estimating` is what any
pass including lib/curvature.glsl calls around its draw, so both read the same parameters.
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import moderngl

from kurv.effects.base import Effect
from kurv.effects.quadric_model import NO_CURVATURE
from kurv.engine.params import param
from kurv.engine.render.frame import Frame
from kurv.engine.render.resources import TextureDesc

CURVATURE = TextureDesc(2, "f4")
# Defines every program that includes lib/shape_operator.glsl needs (the curvature pass, fused
# curvature AO, the G-buffer pass when it writes curvature).
CURVATURE_DEFINES = {"NO_CURVATURE": f"({NO_CURVATURE!r})"}
_GBUFFER_SAMPLERS = ("u_normal",)  # its w is the linear depth (effects/gbuffer.py)


@dataclass
class CurvatureParams:
    """How the estimator tells one surface from another."""

    depth_threshold: float = param(
        2.0, 0.01, 1000.0, unit="pixel footprints",
        doc="A neighbour pixel is on the same surface when the sum of its distance from the "
        "pixel's tangent plane and the pixel's from its tangent plane is at most twice this many "
        "pixel footprints (depth / focal length in pixels)",
    )


class Curvature(Effect):
    """Writes ``curvature`` from ``depth`` and ``normal``."""

    name = "curvature"
    label = "Curvature"
    Params = CurvatureParams
    provides = ("curvature",)

    def __init__(self, rc: Any):
        super().__init__(rc)
        self._border_sampler: moderngl.Sampler | None = None

    def estimator_inputs(self, frame: Frame) -> dict[str, str]:
        """The sampler bindings the estimator reads (the G-buffer), for any pass using it."""
        return {name: frame.resource(name[2:]) for name in _GBUFFER_SAMPLERS}

    @contextlib.contextmanager
    def estimating(self, program: Any) -> Iterator[None]:
        """Around a draw with a program including lib/curvature.glsl: upload the estimator's
        parameters and read the G-buffer through a NEAREST, clamp-to-border-0 sampler, so that
        neighbours outside the frame read as background (no bounds tests in the shader)."""
        program["u_depth_threshold"] = self.params.depth_threshold
        if self._border_sampler is None:
            self._border_sampler = self.rc.ctx.sampler(
                repeat_x=False, repeat_y=False, filter=(moderngl.NEAREST, moderngl.NEAREST),
                border_color=(0.0, 0.0, 0.0, 0.0))
        units = [program[name].value for name in _GBUFFER_SAMPLERS]
        for unit in units:
            self._border_sampler.use(unit)
        try:
            yield
        finally:
            for unit in units:
                self._border_sampler.clear(unit)

    def build(self, frame: Frame) -> str:
        program = self.program("curvature.frag", **CURVATURE_DEFINES)

        def run(pc):
            with self.estimating(program):
                self.draw_on_geometry(pc, program)

        frame.graph.add_pass("curvature", reads=self.estimator_inputs(frame),
                             writes={"curvature": CURVATURE}, run=run, program=program,
                             depth_test=frame.resource("zbuffer"))
        return "curvature"
