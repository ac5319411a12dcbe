"""Curvature AO (Hattori, Kubo and Morishima, GRAPP 2012): occlusion from principal curvatures.

The surface around each pixel is modelled as the quadric z = ½(k_max x² + k_min y²) and its
occlusion within `radius` is computed in closed form per azimuth (no rays, no depth samples):
mode ``exact`` integrates the anisotropic horizon (1/2π) ∫ c*(rκ(φ))² dφ by Gauss–Chebyshev
quadrature on the occluding arc, mode ``paper`` is the paper's isotropic simplification from
k_max + k_min. docs/curvature-ao.md derives both; effects/quadric_model.py is their numpy twin.

Three pipelines, one model:
  * ``two_pass``, the paper's form: the ``curvature`` pass (effects/curvature.py) writes
    (k_max, k_min), then the ``curvature_ao`` pass reads one texel per pixel;
  * ``fused``: one ``curvature_ao_fused`` pass runs the same estimator (with the ``curvature``
    effect's parameters) and the same model, so the curvatures never go through memory (the
    same numbers as ``two_pass``);
  * ``gbuffer``: the G-buffer pass itself writes ``curvature``, from the screen-space
    derivatives of its own interpolated position and normal (`gbuffer_extras`), then the
    ``curvature_ao`` pass reads it as in ``two_pass``. Another estimator, so other numbers:
    per 2x2 quad of one triangle instead of across neighbouring pixels (docs/curvature-ao.md).
Each writes ``ao_raw`` (two_pass and gbuffer also hand their ``curvature`` to the frame, so the
curvature view shows what the AO used); with ``blur`` on, the frame recipe adds the shared blur.
"""

from __future__ import annotations

import contextlib
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from kurv.effects.ao_common import AO_TEXTURE
from kurv.effects.base import AOEffect, AOParams
from kurv.effects.curvature import CURVATURE, CURVATURE_DEFINES, Curvature
from kurv.effects.gbuffer import GBufferExtra
from kurv.effects.quadric_model import DEFAULT_QUADRATURE, MODES, chebyshev_nodes
from kurv.engine.params import param
from kurv.engine.render.frame import Frame
from kurv.engine.render.graph import PassContext
from kurv.engine.render.uniforms import write_uniform

PIPELINES = ("fused", "two_pass", "gbuffer")
# The gbuffer pipeline's request: the G-buffer pass writes curvature from its own derivatives.
GBUFFER_CURVATURE = GBufferExtra("curvature", CURVATURE,
                                 {"WRITE_CURVATURE": 1, **CURVATURE_DEFINES})


@dataclass(frozen=True)
class CurvatureAOParams(AOParams):
    """Parameters of curvature AO (declared once: scene files, --set, the UI)."""

    curvature_scale: float = param(
        1.0, 0.0, 1e3,
        doc="Multiplies both curvatures (the paper's strength control); the model depends on "
        "radius x curvature only, so scale s equals s times the radius",
    )
    mode: str = param(
        "exact", choices=MODES, define="MODE",
        doc="exact: the anisotropic azimuth integral (saddles occlude along their concave "
        "directions); paper: the paper's isotropic Eq. 8 from k_max + k_min",
    )
    quadrature: int = param(
        DEFAULT_QUADRATURE, 1, 32, define="QUADRATURE",
        doc="Nodes of the exact mode's Gauss–Chebyshev rule in cos²(azimuth) on the occluding arc",
    )
    pipeline: str = param(
        "fused", choices=PIPELINES,
        doc="fused: curvature and occlusion in one full-screen pass; two_pass: the paper's "
        "curvature pass, then the occlusion pass (same result); gbuffer: the G-buffer pass "
        "writes curvature from its own derivatives, then the occlusion pass",
    )


class CurvatureAO(AOEffect):
    """Writes ``ao_raw`` from the principal curvatures."""

    name = "curvature_ao"
    label = "Curvature AO"
    Params = CurvatureAOParams

    def gbuffer_extras(self, params: CurvatureAOParams) -> tuple[GBufferExtra, ...]:
        """The ``gbuffer`` pipeline has the G-buffer pass write ``curvature``."""
        return (GBUFFER_CURVATURE,) if params.pipeline == "gbuffer" else ()

    def add(self, frame: Frame, params: CurvatureAOParams,
            gbuffer: Mapping[str, str]) -> dict[str, str]:
        p = params
        out: dict[str, str] = {}
        estimator: Curvature | None = None
        estimator_params: Any = None
        if p.pipeline == "fused":  # the estimator runs inside this pass, with its parameters
            estimator = frame.effect(Curvature)
            estimator_params = frame.params(estimator)
            pass_name = "curvature_ao_fused"
            program = self.program(f"{pass_name}.frag", p, **CURVATURE_DEFINES)
            reads = estimator.estimator_inputs(gbuffer)
        else:
            if p.pipeline == "two_pass":
                out["curvature"] = frame.effect(Curvature).add(frame, gbuffer)
            else:  # gbuffer: written by the G-buffer pass (gbuffer_extras)
                out["curvature"] = gbuffer["curvature"]
            pass_name = "curvature_ao"
            program = self.program(f"{pass_name}.frag", p)
            reads = {"u_curvature": out["curvature"]}
        s, weights = chebyshev_nodes(p.quadrature)
        nodes = np.stack([s, weights], axis=1).astype("f4").tobytes()

        def run(pc: PassContext) -> None:
            program["u_radius_scale"] = p.radius * p.curvature_scale
            write_uniform(program, "u_nodes", nodes)  # optimised out in paper mode
            estimating = (estimator.estimating(program, estimator_params) if estimator
                          else contextlib.nullcontext())
            with estimating:
                self.draw_on_geometry(pc, program)

        self.add_pass(frame, pass_name, reads=reads, writes={"ao_raw": AO_TEXTURE}, run=run,
                      program=program, depth_test=gbuffer["zbuffer"])
        out["ao_raw"] = "ao_raw"
        return out
