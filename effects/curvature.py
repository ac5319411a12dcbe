"""The curvature pass: principal curvatures per pixel, estimated in screen space.

Writes ``curvature`` (RG32F: k_max, k_min in 1/world units, positive = concave, k_max >= k_min)
from the G-buffer's ``normal`` (whose w is the linear depth): the 2x2 shape operator from finite
differences of view positions and normals in the tangent frame, symmetrised, and its eigenvalues
(shaders/lib/curvature.glsl; docs/curvature-ao.md). Curvature AO's two-pass pipeline adds it, and
the frame recipe adds it when the view or an export shows ``curvature`` and the AO effect did
not make it.

The background is (0, 0). A pixel with no neighbour on its own surface along some screen axis
(a one-pixel sliver between depth discontinuities, a surface seen edge-on) has no estimate and
holds `NO_CURVATURE` in both channels: a value no surface has and which every AO mode reads as
open. Mask it with ``curvature[..., 0] > NO_CURVATURE``.

The estimator is also run inside curvature AO's fused pass; `Curvature.estimating` is what any
pass including lib/curvature.glsl calls around its draw, so both read the same parameters (the
``curvature`` effect's).
"""

from __future__ import annotations

import contextlib
from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import moderngl

from kurv.effects.ao_common import scaled_like
from kurv.effects.gbuffer import GBuffer
from kurv.effects.quadric_model import NO_CURVATURE
from kurv.engine.params import param
from kurv.engine.render.effect import Effect
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.graph import PassContext
from kurv.engine.render.resources import TextureDesc

CURVATURE = TextureDesc(2, "f4")
# Defines every program that includes lib/shape_operator.glsl needs (the curvature pass, fused
# curvature AO, the G-buffer pass when it writes curvature).
CURVATURE_DEFINES = {"NO_CURVATURE": f"({NO_CURVATURE!r})"}
_GBUFFER_SAMPLERS = ("u_normal",)  # its w is the linear depth (effects/gbuffer.py)


@dataclass(frozen=True)
class CurvatureParams:
    """How the estimator tells one surface from another."""

    depth_threshold: float = param(
        2.0, 0.01, 1000.0, unit="pixel footprints",
        doc="A neighbour pixel is on the same surface when the sum of its distance from the "
        "pixel's tangent plane and the pixel's from its tangent plane is at most twice this many "
        "pixel footprints (depth / focal length in pixels)",
    )


class Curvature(Effect[CurvatureParams]):
    """Writes ``curvature`` from ``depth`` and ``normal``."""

    name = "curvature"
    label = "Curvature"

    def __init__(self, rc: Any):
        super().__init__(rc)
        self._border_sampler: moderngl.Sampler | None = None

    def estimator_inputs(self, gbuffer: GBuffer) -> dict[str, str]:
        """The sampler bindings the estimator reads (the G-buffer), for any pass using it."""
        return dict.fromkeys(_GBUFFER_SAMPLERS, gbuffer.normal)

    @contextlib.contextmanager
    def estimating(self, program: Any, params: CurvatureParams) -> Iterator[None]:
        """Around a draw with a program including lib/curvature.glsl: upload the estimator's
        parameters and read the G-buffer through a NEAREST, clamp-to-border-0 sampler, so that
        neighbours outside the frame read as background (no bounds tests in the shader)."""
        if "u_depth_threshold" in program:  # the radius-scale estimator has no threshold
            program["u_depth_threshold"] = params.depth_threshold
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

    def add(self, frame: Frame, gbuffer: GBuffer, target: str = "curvature") -> str:
        """Add the curvature pass (with this frame's parameters) writing `target`; its name."""
        params = frame.params(self)
        program = self.program("curvature.frag", params, **CURVATURE_DEFINES)

        def run(pc: PassContext) -> None:
            with self.estimating(program, params):
                self.draw_on_geometry(pc, program)

        self.add_pass(frame, target, reads=self.estimator_inputs(gbuffer),
                      writes={target: scaled_like(CURVATURE, frame, gbuffer.zbuffer)},
                      run=run, program=program,
                      depth_test=gbuffer.zbuffer)
        return target

    def release(self) -> None:
        if self._border_sampler is not None:
            self._border_sampler.release()
            self._border_sampler = None
