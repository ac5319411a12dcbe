"""The composite pass: the lit image, or a debug view of one buffer, into the output target.

Lighting (view ``composite``): with V = (1 - A)^ao_power, albedo x (ambient x V x B + key x
(1 - key_occlusion x (1 - V)) x max(0, n.l)) + E, one key light fixed relative to the camera,
then sRGB encoding, over a dark gradient. E is a glTF material's emissive colour and B =
mix(1, baked, baked_ao) its baked occlusion (the occlusionTexture) when ``baked_ao`` is above 0,
as engines multiply baked and screen-space AO; both come from the G-buffer's ``surface`` target,
which the frame asks for only when they apply. The defaults were chosen by looking at the
shipped models and the Khronos samples (docs/architecture.md, "Lighting and views"): ambient +
key = 1, so an open white surface facing the light is exactly white and nothing clips; an even
split, so the key models the shape; the key from the upper left at 45 degrees; and the AO
darkening all the light (key_occlusion 1, a stand-in for the shadows a crease would get) by
(1 - A)^2.2, which the sRGB encoding turns back into about (1 - A) in display values: a crease
reads in the lit image as dark as in the AO-only view (with 1, an occlusion of 0.3 only took a
white surface from 1.0 to 0.85).

The composite reads one texel of the G-buffer per pixel: ``albedo``, whose alpha holds the key
light's cosine, computed by the G-buffer pass from the shading normal with this effect's light
(`key_light`), and the coverage; then the AO. The sRGB encoding is a polynomial in c^(1/4), not
pow (shaders/composite.frag): docs/performance.md, "A lean frame", has what that saved.

The debug views show one buffer each, as display values on a flat neutral grey: ``ao`` is the
paper's "AO only" figure look, depth and curvature use the colour maps of effects/colormaps.py
(`kurv render` draws their legend, tools/legend.py). Every view is one row of `VIEWS`: its name
(the ``view`` setting), the buffers it shows (bound as ``u_<buffer>``), its colour map and what
it shows; the shader branches on ``VIEW == VIEW_<NAME>``, defines made from the table, so a view
is a row here plus its branch in shaders/composite.frag. A view whose buffers carry no coverage
of their own reads ``depth`` too, to tell the background. The pass never knows which AO ran.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import moderngl
import numpy as np
from pyglm import glm

from kurv.effects.colormaps import CURVATURE_COLORMAP, DEPTH_COLORMAP, LUT_SIZE, lut
from kurv.effects.gbuffer import SURFACE_EXTRA, GBuffer
from kurv.engine.params import param
from kurv.engine.render.effect import Effect
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.graph import PassContext


@dataclass(frozen=True)
class View:
    """One thing the composite can show."""

    name: str
    inputs: tuple[str, ...]  # buffers read (``depth`` where it only masks the background)
    doc: str
    colormap: str | None = None  # matplotlib colour map of a colour-mapped view


VIEWS: tuple[View, ...] = (
    View("composite", ("albedo", "ao"), "the lit image: albedo, key light, ambient x AO"),
    View("ao", ("ao", "depth"), "AO only: visibility 1 - A after the blur (white = open) on grey"),
    View("ao_raw", ("ao_raw", "depth"), "AO only, before the blur"),
    View("curvature", ("curvature", "depth"),
         "mean curvature, diverging RdBu map (red = concave, blue = convex, white = flat)",
         CURVATURE_COLORMAP),
    View("normal", ("normal",), "view-space normal as n / 2 + 1/2 (the geometric normal the AO "
         "reads, see effects/gbuffer.py)"),
    View("depth", ("depth",), "linear depth, viridis from near (yellow) to far (dark blue) over "
         "the scene's bounds", DEPTH_COLORMAP),
    View("albedo", ("albedo",), "base colour"),
    View("baked", ("surface", "depth"), "the model's own baked occlusion (glTF "
         "occlusionTexture), white = open"),
    View("emissive", ("surface", "depth"), "emitted light (glTF emissive)"),
)
VIEW_BY_NAME = {v.name: v for v in VIEWS}


def view_names() -> tuple[str, ...]:
    """The names of every view, in table order."""
    return tuple(VIEW_BY_NAME)


def view_defines(view: View) -> dict[str, Any]:
    """The shader's view constants: ``VIEW_<NAME>`` for every view, and ``VIEW`` for this one."""
    defines = {f"VIEW_{v.name.upper()}": i for i, v in enumerate(VIEWS)}
    defines["VIEW"] = VIEWS.index(view)
    return defines


@dataclass(frozen=True)
class CompositeParams:
    """Lighting of the composite view and scaling of the debug views."""

    ambient: float = param(0.5, 0.0, 4.0, doc="Ambient light, scaled by (1 - A)^ao_power")
    key: float = param(0.5, 0.0, 4.0, doc="Key (directional) light, Lambert")
    key_occlusion: float = param(
        1.0, 0.0, 1.0,
        doc="How much of the AO also darkens the key light (1: all of it, as the ambient)")
    ao_power: float = param(
        2.2, 0.25, 4.0,
        doc="Contrast of the AO in the lit image: light is scaled by (1 - A) to this power (2.2: "
        "display values darken by about 1 - A, as the AO view shows; 1: linear light)")
    light_azimuth: float = param(
        -45.0, -180.0, 180.0, unit="degrees", doc="Key light direction around the view axis"
    )
    light_elevation: float = param(
        45.0, -90.0, 90.0, unit="degrees", doc="Key light elevation above the view direction"
    )
    baked_ao: float = param(
        0.0, 0.0, 1.0,
        doc="How much of a glTF model's own baked occlusion (occlusionTexture) multiplies the "
        "ambient term (0: ignored, as in comparisons)",
    )
    curvature_view_scale: float = param(
        0.05, 1e-4, 100.0, unit="scene radii",
        doc="Curvature view: the colour is 1/2 + tanh(H x this x scene radius) / 2 along the "
        "diverging map, H the mean curvature (1/world units)",
    )


def key_light(params: CompositeParams) -> glm.vec3:
    """The key light's direction in view space (unit, towards the light) from its azimuth and
    elevation: the G-buffer's cosine and the transparent pass use it."""
    az, el = glm.radians(params.light_azimuth), glm.radians(params.light_elevation)
    return glm.normalize(glm.vec3(glm.sin(az) * glm.cos(el), glm.sin(el),
                                  glm.cos(az) * glm.cos(el)))


class Composite(Effect[CompositeParams]):
    """Writes the final image (lit or a debug view) into the imported target `target`."""

    name = "composite"
    label = "Composite"

    def __init__(self, rc: Any):
        super().__init__(rc)
        self._luts: dict[str, Any] = {}  # colour map name -> its LUT_SIZE x 1 texture

    def add(self, frame: Frame, view: View, buffers: Mapping[str, str], gbuffer: GBuffer,
            target: str = "screen", occluded: bool = True) -> str:
        """Add the composite pass showing `view` from `buffers` (the frame's buffers by name:
        its views name what they show) over `gbuffer`, the G-buffer they came from.
        `occluded` False: the frame has no AO (effect ``none``), so the lit view reads none
        (V = 1; the AO views still show the cleared ``ao``)."""
        p = frame.params(self)
        lit_without_ao = view.name == "composite" and not occluded
        reads = {f"u_{name}": buffers[name] for name in view.inputs
                 if not (lit_without_ao and name == "ao")}
        surface = view.name == "composite" and gbuffer.has(SURFACE_EXTRA)
        if surface:  # lit with the emissive colour and the baked occlusion
            reads["u_surface"] = gbuffer.extra(SURFACE_EXTRA)
        transparent = view.name == "composite" and "transparent" in buffers
        if transparent:  # glTF BLEND surfaces over the lit image
            reads["u_transparent"] = buffers["transparent"]
        defines: dict[str, Any] = dict(view_defines(view))
        if "depth" in view.inputs:
            defines["DEPTH_CHANNEL"] = gbuffer.depth_channel
        if lit_without_ao:
            defines["NO_AO"] = 1
        if surface:
            defines["HAS_SURFACE"] = 1
        if transparent:
            defines["HAS_TRANSPARENT"] = 1
        program = self.program("composite.frag", p, **defines)

        def run(pc: PassContext) -> None:
            for name, value in (("u_ambient", p.ambient),
                                ("u_key", p.key), ("u_key_occlusion", p.key_occlusion),
                                ("u_ao_power", p.ao_power),
                                ("u_curvature_scale", p.curvature_view_scale),
                                ("u_baked_ao", p.baked_ao)):
                if name in program:
                    program[name] = value
            self.rc.draw_fullscreen(program)

        colormap = view.colormap
        textures = {"u_colormap": lambda ctx: self._lut(colormap)} if colormap else {}
        self.add_pass(frame, "composite", reads=reads, writes={target: None}, run=run,
                      program=program, textures=textures)
        return target

    def _lut(self, name: str) -> Any:
        """The colour map's texture: RGB8 display values, linear filtering between texels (the
        shader samples texel centres, so the ends are the map's ends), made on first use."""
        if name not in self._luts:
            values = np.round(lut(name) * 255).astype(np.uint8).reshape(1, LUT_SIZE, 3)
            texture = self.rc.ctx.texture((LUT_SIZE, 1), 3, values.tobytes())
            texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
            texture.repeat_x = texture.repeat_y = False
            self._luts[name] = texture
        return self._luts[name]

    def release(self) -> None:
        """Free the colour-map textures (made again when next drawn)."""
        for texture in self._luts.values():
            texture.release()
        self._luts.clear()
