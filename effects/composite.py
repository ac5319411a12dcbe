"""The composite pass: the lit image, or a debug view of one buffer, into the output target.

Lighting (view ``composite``): albedo x (ambient x (1 - A) x B + key x max(0, n.l)) + E, with
one key light fixed relative to the camera, then sRGB encoding. E is a glTF material's emissive
colour and B = mix(1, baked, baked_ao) its baked occlusion (the occlusionTexture) when
``baked_ao`` is above 0, as engines multiply baked and screen-space AO; both come from the
G-buffer's ``surface`` target, which the frame asks for only when they apply.
The debug views show one buffer each.
Every view is one row of `VIEWS`: its name (the ``view`` setting), the buffers it shows (bound as
``u_<buffer>``) and what it shows; the shader branches on ``VIEW == VIEW_<NAME>``, defines made
from the table, so a view is a row here plus its branch in shaders/composite.frag. The pass never
knows which AO ran.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from pyglm import glm

from kurv.engine.params import param
from kurv.engine.render.effect import Effect
from kurv.engine.render.frame import Frame
from kurv.engine.render.graph import PassContext


@dataclass(frozen=True)
class View:
    """One thing the composite can show."""

    name: str
    inputs: tuple[str, ...]  # buffers read besides ``depth`` (which masks the background)
    doc: str


VIEWS: tuple[View, ...] = (
    View("composite", ("albedo", "normal", "ao"), "the lit image: albedo, key light, ambient x AO"),
    View("ao", ("ao",), "visibility 1 - A after the blur (white = open)"),
    View("ao_raw", ("ao_raw",), "visibility 1 - A before the blur"),
    View("curvature", ("curvature",),
         "mean curvature, diverging map (red = concave, blue = convex)"),
    View("normal", ("normal",), "view-space normal as n / 2 + 1/2"),
    View("depth", (), "linear depth from near (white) to far (black) over the scene's bounds"),
    View("albedo", ("albedo",), "base colour"),
    View("baked", ("surface",), "the model's own baked occlusion (glTF occlusionTexture), "
         "white = open"),
    View("emissive", ("surface",), "emitted light (glTF emissive)"),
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

    ambient: float = param(0.8, 0.0, 4.0, doc="Ambient light, scaled by (1 - A)")
    key: float = param(0.3, 0.0, 4.0, doc="Key (directional) light, Lambert")
    light_azimuth: float = param(
        -35.0, -180.0, 180.0, unit="degrees", doc="Key light direction around the view axis"
    )
    light_elevation: float = param(
        40.0, -90.0, 90.0, unit="degrees", doc="Key light elevation above the view direction"
    )
    baked_ao: float = param(
        0.0, 0.0, 1.0,
        doc="How much of a glTF model's own baked occlusion (occlusionTexture) multiplies the "
        "ambient term (0: ignored, as in comparisons)",
    )
    curvature_view_scale: float = param(
        0.05, 1e-4, 100.0, unit="scene radii",
        doc="Curvature view: mean curvature (1/world units) times this times the scene radius "
        "gives full colour",
    )


class Composite(Effect):
    """Writes the final image (lit or a debug view) into the imported target `target`."""

    name = "composite"
    label = "Composite"
    Params = CompositeParams

    def add(self, frame: Frame, view: View, buffers: Mapping[str, str],
            target: str = "screen") -> str:
        """Add the composite pass showing `view` from `buffers` (name -> resource)."""
        p = frame.params(self)
        reads = {"u_depth": buffers["depth"]}
        reads.update({f"u_{name}": buffers[name] for name in view.inputs})
        surface = view.name == "composite" and "surface" in buffers
        if surface:  # lit with the emissive colour and the baked occlusion
            reads["u_surface"] = buffers["surface"]
        transparent = view.name == "composite" and "transparent" in buffers
        if transparent:  # glTF BLEND surfaces over the lit image
            reads["u_transparent"] = buffers["transparent"]
        defines: dict[str, Any] = dict(view_defines(view))
        if surface:
            defines["HAS_SURFACE"] = 1
        if transparent:
            defines["HAS_TRANSPARENT"] = 1
        program = self.program("composite.frag", p, **defines)

        def run(pc: PassContext) -> None:
            az, el = glm.radians(p.light_azimuth), glm.radians(p.light_elevation)
            light = glm.normalize(glm.vec3(glm.sin(az) * glm.cos(el), glm.sin(el),
                                           glm.cos(az) * glm.cos(el)))
            for name, value in (("u_light_dir", light), ("u_ambient", p.ambient),
                                ("u_key", p.key), ("u_curvature_scale", p.curvature_view_scale),
                                ("u_baked_ao", p.baked_ao)):
                if name in program:
                    program[name] = value
            self.rc.draw_fullscreen(program)

        self.add_pass(frame, "composite", reads=reads, writes={target: None}, run=run,
                      program=program)
        return target
