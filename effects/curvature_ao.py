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

Those pipelines measure the curvature at the scale of a pixel (``scale = pixel``, the paper's
estimator). ``scale = radius`` and ``multi`` measure it at the scale of the occlusion instead:
per azimuth, the circle (or parabola) tangent at the pixel's point through the visible surface
at a fraction of the radius on either side, the occluding side only, and the occlusion of each
side's horizon (shaders/lib/radius_curvature.glsl, one pass; the pipelines
two_pass and gbuffer carry two curvatures through a texture and so are always the pixel scale).
docs/curvature-ao.md has the measurements behind the defaults.

``scale = area`` (the default, issue 19) keeps the circle model of the radius scale, adds the
samples' own elevations (separate parts within the radius), takes two distances per side and
smooth weights instead of the hard cut-off, and turns its azimuths per pixel by a fixed 4x4
pattern that a depth-aware resolve pass averages out (no silhouette echoes, no noise); optionally
its samples read a nearest-surface pyramid (`levels`). Shaders: curvature_ao_area.frag,
lib/area_horizon.glsl, curvature_ao_resolve.frag / curvature_ao_tent.frag,
curvature_ao_pyramid.frag. It is always the exact mode, the circle, the screen placement and the
shading normal (`mode`, `surface`, `placement` and `normal` are the other scales' knobs).
Its slice's thin-occluder heuristic stretches only the samples of sides that do not read as a
wall joined to the pixel's surface (`thin_test = linked`, the third study), and a side whose
samples would leave the screen is moved in to its edge, the circle of a sample moved in by half
its reach or more fading out (`offscreen = horizon`), so that every side counts at every pixel.
Presets: ``radius`` (issue 11's radius scale, the default before), ``multi``, ``paper``,
``fade`` (the first area estimator), ``second`` (the second study's area estimator).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import Any

import numpy as np

from kurv.effects.ao_common import AO_TEXTURE, ao_texture, at_scale
from kurv.effects.base import AOBuffers, AOEffect, AOParams
from kurv.effects.curvature import CURVATURE, CURVATURE_DEFINES, Curvature
from kurv.effects.gbuffer import GBuffer, GBufferExtra, GBufferInput
from kurv.effects.quadric_model import DEFAULT_QUADRATURE, MODES, chebyshev_nodes
from kurv.engine.params import param, when
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.graph import PassContext
from kurv.engine.render.resources import TextureDesc
from kurv.engine.render.uniforms import set_uniforms, write_uniform

PIPELINES = ("fused", "two_pass", "gbuffer")
SCALES = ("pixel", "radius", "multi", "area")
SURFACES = ("auto", "parabola", "circle")
NORMALS = ("shading", "geometric")
PLACEMENTS = ("tangent", "screen")
# Sample distances, as fractions of the radius (in the tangent plane, or as its footprint
# r f / d pixels on the screen), of the radius-scale estimator: one scale (`radius`) or the mean
# occlusion of two (`multi`); chosen by the study in docs/curvature-ao.md.
SCALE_FRACTIONS = {"radius": (0.75,), "multi": (0.5, 1.0)}
AZIMUTHS = 4  # per scale; both sides of each: 8 samples per scale
MAX_OFFSET = 0.25  # longest sample offset, as a fraction of the shorter image side
CUTOFF = 2.0  # samples farther than this many radii from the pixel's point do not count
INTERLEAVES = ("off", "2x2", "4x4")
OFFSCREEN = ("skip", "open", "edge", "horizon")  # scale = area: a side that leaves the screen
AREA_ONLY = when(estimator_scale="area")  # the area estimator's knobs
AREA_INTERLEAVED = when(estimator_scale="area", interleave=("2x2", "4x4"))
AREA_SLICE = when(estimator_scale="area", direct=True, occluder="slice")  # the slice's knobs
AREA_LINKED = when(estimator_scale="area", direct=True, occluder="slice", thin_test="linked")
# Between the area estimator's main pass and its resolve: (A, 1) for the 2x2 tent's linear
# fetches, (A, linear depth) for the 4x4 filter's depth test.
RESOLVE_INPUT = {"2x2": TextureDesc(2, "f2", filter="linear"), "4x4": TextureDesc(2, "f4")}
# The gbuffer pipeline's request: the G-buffer pass writes curvature from its own derivatives.
GBUFFER_CURVATURE = GBufferExtra("curvature", CURVATURE, CURVATURE_DEFINES)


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
        applies=when(estimator_scale=("pixel", "radius", "multi")),
        doc="exact: the anisotropic azimuth integral (saddles occlude along their concave "
        "directions); paper: the paper's isotropic Eq. 8 from k_max + k_min",
    )
    quadrature: int = param(
        DEFAULT_QUADRATURE, 1, 32, define="QUADRATURE",
        applies=when(mode="exact", estimator_scale="pixel"),
        doc="Nodes of the exact mode's Gauss–Chebyshev rule in cos²(azimuth) on the occluding arc",
    )
    pipeline: str = param(
        "fused", choices=PIPELINES,
        doc="fused: curvature and occlusion in one full-screen pass; two_pass: the paper's "
        "curvature pass, then the occlusion pass (same result); gbuffer: the G-buffer pass "
        "writes curvature from its own derivatives, then the occlusion pass",
    )
    scale: str = param(
        "area", choices=SCALES,
        doc="pixel: curvature from the one-pixel stencil (the paper's estimator); radius: "
        "curvature between each pixel and the visible surface 0.75 radius away in 4 azimuths, "
        "both sides (8 samples); multi: the mean occlusion of 0.5 and 1 radius (16 samples); "
        "area: the circle and the samples' own elevations at two distances, azimuths turned per "
        "pixel by a fixed 4x4 pattern and resolved (docs/curvature-ao.md). "
        "Pipelines two_pass and gbuffer use the pixel scale",
    )
    # Not a define of its own: "auto" is resolved by the scale first (`surface_model`), and the
    # shaders' SURFACE is the model in force, 0 parabola, 1 circle (`_surface_define`).
    surface: str = param(
        "auto", choices=SURFACES, applies=when(estimator_scale=("pixel", "radius", "multi")),
        doc="The surface along each azimuth: parabola (horizon c*(r k)), circle (sin h = "
        "min(r k / 2, 1), exact inside spheres); auto: parabola at the pixel scale, circle at "
        "the radius scales",
    )
    placement: str = param(
        "screen", choices=PLACEMENTS, define="PLACEMENT",
        applies=when(estimator_scale=("radius", "multi")),
        doc="Where the radius scales sample: at that distance's footprint r f / d pixels along "
        "fixed screen directions (screen: cheap and smooth, but stretched along slanted "
        "surfaces), or at the screen positions of tangent-plane points that distance away "
        "(tangent: one projection more per sample)",
    )
    normal: str = param(
        "shading", choices=NORMALS, define="NORMAL",
        applies=when(estimator_scale=("radius", "multi")),
        doc="Tangent plane of the radius scales: the G-buffer's shading normal, or the visible "
        "facet's normal from the neighbours' depths (4 more samples; better on coarse, flat-"
        "faceted models)",
    )
    # The area estimator (scale = area; shaders/lib/area_horizon.glsl): its knobs, chosen by the
    # study in docs/curvature-ao.md.
    azimuths: int = param(2, 1, 8, define="AREA_AZIMUTHS", applies=AREA_ONLY,
                          doc="scale = area: azimuths per pixel over a half turn, each sampled "
                          "on both sides")
    distances: int = param(2, 1, 4, define="DISTANCES", applies=AREA_ONLY,
                           doc="scale = area: samples per side, evenly spaced out to reach")
    reach: float = param(0.8, 0.1, 2.0, unit="radii", applies=AREA_ONLY,
                         doc="scale = area: the farthest sample's distance (its footprint on "
                         "the screen)")
    levels: int = param(0, 0, 4, define="LEVELS", applies=AREA_ONLY,
                        doc="scale = area: levels of the nearest-surface pyramid the samples "
                        "read (0: single texels of the G-buffer, as the radius scale)")
    area: float = param(0.25, 0.0, 1.0, applies=AREA_ONLY,
                        doc="scale = area: the pyramid block a sample reads, as a fraction of "
                        "its distance from the pixel")
    interleave: str = param("4x4", choices=INTERLEAVES, applies=AREA_ONLY,
                            doc="scale = area: turn the azimuths per pixel by a fixed 2x2 or 4x4 "
                            "pattern and average it out in a resolve pass (no noise: the same "
                            "image every frame); 2x2: a 3x3 tent in one pass, 4x4: a depth-aware "
                            "[1 2 2 2 1] filter in two")
    circle: str = param("far", choices=("mean", "far"), define="CIRCLE", applies=AREA_ONLY,
                        doc="scale = area: the circle model from every sample of a side (the "
                        "mean of their occlusions) or from its farthest only")
    direct: bool = param(True, define="DIRECT", applies=AREA_ONLY,
                         doc="scale = area: a side also occludes up to its samples' own "
                         "elevation within the radius (separate parts, fine structure)")
    occluder: str = param("slice", choices=("fade", "column", "slice"), define="OCCLUDER",
                          applies=when(estimator_scale="area", direct=True),
                          doc="scale = area: what a sample's own elevation stands for; slice: "
                          "GTAO's horizon in the plane through the view vector and the screen "
                          "direction, integrated about the projected normal (a part in front "
                          "closes a side up to and past the normal); fade: an occluder up to "
                          "it, weighted by the falloff ramp; column: the top of a column "
                          "`thickness` deep, which blocks the elevations between its foot and "
                          "its top as far as the rays stay within the radius")
    thickness: float = param(1.0, 0.05, 8.0, unit="radii",
                             applies=when(estimator_scale="area", direct=True,
                                          occluder="column"),
                             doc="scale = area, occluder = column: the columns' depth")
    thin: float = param(1.25, 0.0, 8.0, applies=AREA_SLICE,
                        doc="scale = area, occluder = slice: XeGTAO's thin-occluder heuristic, "
                        "the falloff reads a sample's distance with its view-depth part "
                        "stretched by 1 + thin (parts far in front count less)")
    thin_test: str = param("linked", choices=("all", "linked"), define="THIN_TEST",
                           applies=AREA_SLICE,
                           doc="scale = area, occluder = slice: which samples `thin` stretches; "
                           "all: every one (XeGTAO); linked: a side whose samples all rise "
                           "above the tangent plane (a wall joined to the pixel's surface, a "
                           "fin beside a slot's floor, not a separate part in front) keeps "
                           "only 1 - link_drop of the stretch (with distances = 1 the one "
                           "sample judges itself: where it rises, it is joined)")
    link_rise: float = param(0.1, 0.01, 1.0, applies=AREA_LINKED,
                             doc="scale = area, thin_test = linked: the sine of elevation of a "
                             "side's lowest sample from which the side counts as joined (the "
                             "stretch fades out linearly up to it)")
    link_drop: float = param(0.6, 0.0, 1.0, applies=AREA_LINKED,
                             doc="scale = area, thin_test = linked: the share of the stretch a "
                             "joined side drops (1: all of it)")
    cut: float = param(1.0, 0.5, 4.0, unit="radii", applies=AREA_ONLY,
                       doc="scale = area: where a sample's weight in the circle model starts "
                       "to fall (to 0 at cut + 0.5)")
    falloff: float = param(1.0, 0.0, 4.0, unit="radii", applies=AREA_ONLY,
                           doc="scale = area: where a sample's own elevation starts to fade "
                           "(to 0 at falloff + 0.5)")
    max_offset: float = param(0.5, 0.05, 0.5, unit="image sides",
                              applies=AREA_ONLY,
                              doc="scale = area: the longest sample offset, as a fraction of "
                              "the image's shorter side")
    clamp: str = param("together", choices=("each", "together"), define="CLAMP", applies=AREA_ONLY,
                       doc="scale = area: where the farthest offset would pass the longest "
                       "allowed (max_offset), cap each sample's offset alone (they meet at the "
                       "cap) or shorten all alike (they keep their spacing)")
    offscreen: str = param("horizon", choices=OFFSCREEN, define="OFFSCREEN", applies=AREA_ONLY,
                           doc="scale = area: a side whose farthest sample leaves the screen: "
                           "skip: it takes no part (the other sides' mean stands for it); "
                           "open: it counts, its samples off the screen read as open; edge: it "
                           "counts, its samples off the screen moved in along it to the edge "
                           "(every side counts at every pixel: a round shadow near the screen's "
                           "edges stays round); horizon: as edge, but a moved sample's circle "
                           "fades out as it is moved in to half its reach (its horizon in the "
                           "slice still counts)")
    stagger: float = param(1.0, 0.0, 1.0, unit="sample spacings", applies=AREA_INTERLEAVED,
                           doc="scale = area, interleave on: the pattern also moves each nearer "
                           "sample in by up to this much of the samples' spacing, a different "
                           "amount per pixel of the tile, which the resolve averages (more "
                           "distances at no cost per pixel)")
    stagger_far: float = param(0.5, 0.0, 1.0, unit="sample spacings",
                               applies=AREA_INTERLEAVED,
                               doc="scale = area, interleave on: the same for the farthest "
                               "sample (the circle model's)")
    gain: float = param(1.0, 0.5, 2.0, applies=AREA_ONLY,
                        doc="scale = area: multiplies the occlusion (clamped to 1): a "
                        "calibration of the estimator's under-occlusion")
    tolerance: float = param(1.0, 0.0, 100.0, unit="pixel footprints",
                             applies=AREA_INTERLEAVED,
                             doc="scale = area, interleave on: how far off the pixel's tangent "
                             "plane, per pixel of offset, a resolve tap may lie (about the sine "
                             "of the steepest crease the resolve averages across)")
    balance: bool = param(False, applies=when(estimator_scale="area", interleave="4x4"),
                          doc="scale = area, interleave = 4x4: the resolve keeps the pattern's "
                          "4 phases per axis at equal weight where it rejects taps (a rejected "
                          "tap's phase falls back on the tap 4 pixels on: 7 taps per axis), so "
                          "the pattern does not show beside creases and silhouettes")

    def estimator_scale(self) -> str:
        """The scale in force: `scale`, except that two_pass and gbuffer carry (k_max, k_min)
        through a texture and so are the pixel-scale estimator."""
        return self.scale if self.pipeline == "fused" else "pixel"

    def surface_model(self) -> str:
        """The surface model in force: `surface`, with auto resolved by the scale."""
        if self.surface != "auto":
            return self.surface
        return "parabola" if self.estimator_scale() == "pixel" else "circle"


def azimuth_table(scales: int, azimuths: int = AZIMUTHS) -> np.ndarray:
    """(cos, sin) of the sampled azimuths, (scales * azimuths, 2) float32.

    Angles j π / azimuths over a half turn (each is sampled on both sides), the set of scale i
    turned by i π / (azimuths · scales), so that two scales interleave rather than repeat.
    """
    j = np.arange(azimuths)
    phi = np.concatenate([(j + i / scales) * np.pi / azimuths for i in range(scales)])
    return np.stack([np.cos(phi), np.sin(phi)], axis=1).astype("f4")


def _surface_define(p: CurvatureAOParams) -> int:
    """The SURFACE define: the index of the surface model in force (0 parabola, 1 circle)."""
    return SURFACES.index(p.surface_model()) - 1


class CurvatureAO(AOEffect[CurvatureAOParams]):
    """Writes ``ao_raw`` from the principal curvatures."""

    name = "curvature_ao"
    label = "Curvature AO"
    # radius: issue 11's radius scale (the default before issue 19, the same images bit for
    # bit); multi: its mean of two sample distances (16 samples); paper: the paper's estimator
    # and model, as before issue 11; fade: the first area estimator (issue 19's first default,
    # the same images bit for bit: two thirds of the slice's cost on llvmpipe, a higher MAE);
    # second: the second study's default (the slice with XeGTAO's stretch on every sample, the
    # same images bit for bit), before the third study linked the stretch to separate parts
    # and moved the sides that leave the screen in to its edge; high: the default's estimator
    # with more samples, 3 azimuths x 3 distances x 2 sides (18 in place of 8), the fourth
    # study's pick (benchmarks/results/curvature-area4-gate.md).
    # docs/curvature-ao.md has them measured.
    presets = {"radius": {"scale": "radius"}, "multi": {"scale": "multi"},
               "paper": {"scale": "pixel", "mode": "paper"},
               "fade": {"occluder": "fade", "stagger": 0.0, "stagger_far": 0.0,
                        "clamp": "each", "max_offset": 0.25, "offscreen": "skip"},
               "second": {"thin_test": "all", "thin": 1.0, "offscreen": "skip"},
               "high": {"azimuths": 3, "distances": 3}}

    def gbuffer_inputs(self, params: CurvatureAOParams) -> tuple[GBufferInput, ...]:
        """The estimators read the RGBA32F normal and depth; the ``gbuffer`` pipeline reads
        only the curvature the G-buffer pass wrote."""
        return () if params.pipeline == "gbuffer" else ("normal_depth",)

    def gbuffer_extras(self, params: CurvatureAOParams) -> tuple[GBufferExtra, ...]:
        """The ``gbuffer`` pipeline has the G-buffer pass write ``curvature``."""
        return (GBUFFER_CURVATURE,) if params.pipeline == "gbuffer" else ()

    def add(self, frame: Frame, params: CurvatureAOParams,
            gbuffer: GBuffer) -> AOBuffers:
        p = params
        if p.estimator_scale() == "area":
            return self._add_area_scale(frame, p, gbuffer)
        if p.estimator_scale() != "pixel":
            return self._add_radius_scale(frame, p, gbuffer)
        curvature = None  # what the occlusion pass reads (two_pass, gbuffer), handed on
        estimator: Curvature | None = None
        estimator_params: Any = None
        if p.pipeline == "fused":  # the estimator runs inside this pass, with its parameters
            estimator = frame.effect(Curvature)
            estimator_params = frame.params(estimator)
            pass_name = "curvature_ao_fused"
            program = self.program(f"{pass_name}.frag", p, SURFACE=_surface_define(p),
                                   **CURVATURE_DEFINES)
            reads = estimator.estimator_inputs(gbuffer)
        else:
            if p.pipeline == "two_pass":
                # at half size under its own name: the frame's curvature view is full size
                full = frame.graph.desc(gbuffer.zbuffer).scale == 1.0
                curvature = frame.effect(Curvature).add(
                    frame, gbuffer, "curvature" if full else "curvature_half")
            else:  # gbuffer: written by the G-buffer pass (gbuffer_extras)
                curvature = gbuffer.extra(GBUFFER_CURVATURE)
            pass_name = "curvature_ao"
            program = self.program(f"{pass_name}.frag", p, SURFACE=_surface_define(p))
            reads = {"u_curvature": curvature}
        s, weights = chebyshev_nodes(p.quadrature)
        nodes = np.stack([s, weights], axis=1).astype("f4").tobytes()

        def run(pc: PassContext) -> None:
            program["u_radius_scale"] = p.world_radius * p.curvature_scale
            write_uniform(program, "u_nodes", nodes)  # optimised out in paper mode
            estimating = (estimator.estimating(program, estimator_params) if estimator
                          else contextlib.nullcontext())
            with estimating:
                self.draw_on_geometry(pc, program)

        self.add_pass(frame, pass_name, reads=reads,
                      writes={"ao_raw": ao_texture(frame, gbuffer)}, run=run, program=program,
                      depth_test=gbuffer.zbuffer)
        return AOBuffers("ao_raw", curvature)

    def _add_radius_scale(self, frame: Frame, p: CurvatureAOParams,
                          gbuffer: GBuffer) -> AOBuffers:
        """The one pass of scale = radius | multi (shaders/curvature_ao_radius.frag)."""
        fractions = SCALE_FRACTIONS[p.estimator_scale()]
        program = self.program("curvature_ao_radius.frag", p, SURFACE=_surface_define(p),
                               SCALE_COUNT=len(fractions), AZIMUTHS=AZIMUTHS)
        # The G-buffer through the curvature estimator's NEAREST, clamp-to-border-0 sampler.
        estimator = frame.effect(Curvature)
        estimator_params = frame.params(estimator)
        scales = np.asarray(fractions, dtype="f4").tobytes()
        azimuths = azimuth_table(len(fractions)).tobytes()

        def run(pc: PassContext) -> None:
            w, h = pc.size
            set_uniforms(program, {"u_radius": p.world_radius,
                                   "u_radius_scale": p.world_radius * p.curvature_scale,
                                   "u_max_px": max(1.0, MAX_OFFSET * min(w, h)),
                                   "u_cutoff2": (CUTOFF * p.world_radius) ** 2})
            write_uniform(program, "u_scales", scales)
            write_uniform(program, "u_azimuths", azimuths)
            with estimator.estimating(program, estimator_params):
                self.draw_on_geometry(pc, program)

        self.add_pass(frame, "curvature_ao_radius", reads=estimator.estimator_inputs(gbuffer),
                      writes={"ao_raw": ao_texture(frame, gbuffer)}, run=run, program=program,
                      depth_test=gbuffer.zbuffer)
        return AOBuffers("ao_raw")

    def _add_area_scale(self, frame: Frame, p: CurvatureAOParams,
                        gbuffer: GBuffer) -> AOBuffers:
        """scale = area: the nearest-surface pyramid (shaders/curvature_ao_pyramid.frag, one pass
        per level), the main pass (shaders/curvature_ao_area.frag) and, with interleave on, the
        two resolve passes (shaders/curvature_ao_resolve.frag)."""
        estimator = frame.effect(Curvature)  # its NEAREST, clamp-to-border-0 G-buffer sampler
        estimator_params = frame.params(estimator)
        levels: list[str] = []
        base = frame.graph.desc(gbuffer.zbuffer).scale  # full or half (ao_resolution)
        ao_desc = ao_texture(frame, gbuffer)
        for level in range(1, p.levels + 1):
            name = f"curvature_ao_level{level}"
            build = self.program("curvature_ao_pyramid.frag", FROM_GBUFFER=int(level == 1))
            source = gbuffer.normal if level == 1 else levels[-1]

            def run_level(pc: PassContext, build: Any = build) -> None:
                self.rc.draw_fullscreen(build)

            self.add_pass(frame, name, reads={"u_source": source},
                          writes={name: TextureDesc(4, "f4", scale=base * 0.5 ** level,
                                                    filter="linear")},
                          run=run_level, program=build)
            levels.append(name)
        tile = {"off": 1, "2x2": 2, "4x4": 4}[p.interleave]
        program = self.program("curvature_ao_area.frag", p, TILE=tile)
        reads = estimator.estimator_inputs(gbuffer)
        reads.update({f"u_level{i + 1}": name for i, name in enumerate(levels)})
        distances = (p.reach * np.arange(1, p.distances + 1) / p.distances).astype("f4")
        phi = np.arange(p.azimuths) * np.pi / p.azimuths
        azimuths = np.stack([np.cos(phi), np.sin(phi)], axis=1).astype("f4").tobytes()
        main_out = "curvature_ao_interleaved" if tile > 1 else "ao_raw"

        def run(pc: PassContext) -> None:
            w, h = pc.size
            set_uniforms(program, {"u_radius": p.world_radius,
                                   "u_radius_scale": p.world_radius * p.curvature_scale,
                                   "u_max_px": max(1.0, p.max_offset * min(w, h)),
                                   "u_area": p.area,
                                   "u_stagger": (p.stagger, p.stagger_far),
                                   "u_gain": p.gain,
                                   "u_thickness": p.thickness,
                                   "u_thin": p.thin,
                                   "u_link": (p.link_rise, p.link_drop),
                                   "u_circle_cut": (p.cut ** 2, (p.cut + 0.5) ** 2),
                                   "u_direct_falloff": (p.falloff, p.falloff + 0.5)})
            write_uniform(program, "u_distances", distances.tobytes())
            write_uniform(program, "u_azimuths", azimuths)
            with estimator.estimating(program, estimator_params):
                self.draw_on_geometry(pc, program)

        main_desc = at_scale(RESOLVE_INPUT.get(p.interleave, AO_TEXTURE), base)
        self.add_pass(frame, "curvature_ao_area", reads=reads, writes={main_out: main_desc},
                      run=run, program=program, depth_test=gbuffer.zbuffer)
        if tile == 2:
            tent = self.program("curvature_ao_tent.frag")

            def run_tent(pc: PassContext) -> None:
                self.draw_on_geometry(pc, tent)

            self.add_pass(frame, "curvature_ao_resolve", reads={"u_ao": main_out},
                          writes={"ao_raw": ao_desc}, run=run_tent, program=tent,
                          depth_test=gbuffer.zbuffer)
        elif tile == 4:
            self.add_resolve(frame, p, main_out, gbuffer)
        return AOBuffers("ao_raw")

    def add_resolve(self, frame: Frame, p: CurvatureAOParams, source: str,
                    gbuffer: GBuffer) -> str:
        """The 4x4 pattern's two resolve passes (shaders/curvature_ao_resolve.frag) from
        `source`, the main pass's RG32F (A, linear depth), guided by the G-buffer's ``normal``
        (RGBA32F, linear depth in w) and depth-tested against its ``zbuffer``; they write
        ``ao_raw``, whose name this returns."""
        base = frame.graph.desc(gbuffer.zbuffer).scale  # full or half (ao_resolution)
        for axis, final in (((1, 0), 0), ((0, 1), 1)):
            resolve = self.program("curvature_ao_resolve.frag", FINAL=final,
                                   BALANCE=int(p.balance))
            target = "ao_raw" if final else "curvature_ao_resolve_h"

            def run_resolve(pc: PassContext, resolve: Any = resolve,
                            axis: tuple[int, int] = axis) -> None:
                set_uniforms(resolve, {"u_axis": axis, "u_tolerance": p.tolerance})
                self.draw_on_geometry(pc, resolve)

            self.add_pass(frame, f"curvature_ao_resolve_{'v' if final else 'h'}",
                          reads={"u_ao": source, "u_normal": gbuffer.normal},
                          writes={target: ao_texture(frame, gbuffer) if final
                                  else at_scale(RESOLVE_INPUT["4x4"], base)},
                          run=run_resolve, program=resolve, depth_test=gbuffer.zbuffer)
            source = target
        return "ao_raw"
