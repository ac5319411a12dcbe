"""The composite pass: the lit image, or a debug view of one buffer, into the output target.

Lighting (view ``composite``): albedo x (ambient x (1 - A) + key x max(0, n.l)), with one key
light fixed relative to the camera, then sRGB encoding. The debug views show one buffer:
``ao`` and ``ao_raw`` as visibility 1 - A (white = open), ``normal`` as n / 2 + 1/2, ``depth``
from near (white) to far (black) over the scene's bounds, ``albedo``, and ``curvature`` as the mean
curvature in a diverging map (red = concave, blue = convex). The pass never knows which AO ran.
"""

from __future__ import annotations

from dataclasses import dataclass

from pyglm import glm

from kurv.effects.base import Effect
from kurv.engine.params import param
from kurv.engine.render.frame import Frame

# View name -> resources it shows (the depth is always read, to mask the background).
VIEW_INPUTS: dict[str, tuple[str, ...]] = {
    "composite": ("albedo", "normal", "ao"),
    "ao": ("ao",),
    "ao_raw": ("ao_raw",),
    "curvature": ("curvature",),
    "normal": ("normal",),
    "depth": (),
    "albedo": ("albedo",),
}
VIEWS = tuple(VIEW_INPUTS)


@dataclass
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
    curvature_view_scale: float = param(
        0.05, 1e-4, 100.0, unit="scene radii",
        doc="Curvature view: mean curvature (1/world units) times this times the scene radius "
        "gives full colour",
    )


class Composite(Effect):
    """Writes the final image (lit or a debug view) into the imported target ``screen``."""

    name = "composite"
    label = "Composite"
    Params = CompositeParams

    def build(self, frame: Frame) -> str:
        view = frame.settings.view
        if view not in VIEW_INPUTS:
            raise KeyError(f"unknown view '{view}'")
        reads = {"u_depth": frame.resource("depth")}
        has_ao = True
        for res in VIEW_INPUTS[view]:
            resolved = frame.resource(res)
            if resolved is None:  # no AO effect: A = 0
                has_ao = False
                continue
            reads[f"u_{res}"] = resolved
        program = self.program("composite.frag", VIEW=VIEWS.index(view), HAS_AO=int(has_ao))
        p = self.params

        def run(pc):
            az, el = glm.radians(p.light_azimuth), glm.radians(p.light_elevation)
            light = glm.normalize(glm.vec3(glm.sin(az) * glm.cos(el), glm.sin(el),
                                           glm.cos(az) * glm.cos(el)))
            for name, value in (("u_light_dir", light), ("u_ambient", p.ambient),
                                ("u_key", p.key), ("u_curvature_scale", p.curvature_view_scale)):
                if name in program:
                    program[name] = value
            self.rc.draw_fullscreen(program)

        frame.graph.add_pass("composite", reads=reads, writes={"screen": None}, run=run,
                             program=program)
        return "screen"
