"""kurv's frame: the settings every frame is configured by, and the recipe that declares it.

The recipe is one linear function in the shape of Frostbite's FrameGraph and Granite's effect
functions ("graph + inputs -> output handles"): each step is an effect adding its passes to the
frame's graph and returning the names of what it wrote, and the next step is handed those names.
Nothing is pulled on demand: the order below is the order of the frame, and the graph culls
what no later pass, export or output reads (an AO effect behind the ``normal`` view, say).

    gbuffer(extras the AO effect asks for)  -> depth, normal, albedo, zbuffer [, extras]
    the AO effect (``none`` writes A = 0)    -> ao_raw [, curvature]
    its blur, if its ``blur`` is on          -> ao        (else ao is ao_raw; the shared
                                                           blur unless it has its own)
    curvature, if shown or exported and not made yet
    transparent, if the view is composite and the scene has glTF alpha BLEND surfaces
    composite(view)                          -> screen
    overlays (the demo's UI)                 -> screen
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache
from typing import Any

from kurv.effects.base import AOEffect
from kurv.effects.composite import VIEW_BY_NAME, Composite, view_names
from kurv.effects.curvature import Curvature
from kurv.effects.gbuffer import GBuffer, surface_extra
from kurv.effects.transparent import Transparent
from kurv.engine.params import param
from kurv.engine.render.config import size_param
from kurv.engine.render.frame import Frame

DEFAULT_SIZE = (1280, 960)
DEFAULT_EFFECT = "curvature_ao"  # the heart of kurv
# What a frame can hand back for reading (``kurv render --aov NAME=...``, the Python API).
EXPORTS = ("depth", "normal", "albedo", "curvature", "ao_raw", "ao")


@cache
def frame_settings(ao_effects: tuple[str, ...]) -> type:
    """The frame-level settings of a pipeline whose AO effects are `ao_effects` (the choices of
    ``effect``): a scene file's top-level keys; ``--size``, ``--effect`` and ``--view`` on the
    command line; the demo's selectors."""
    default_effect = DEFAULT_EFFECT if DEFAULT_EFFECT in ao_effects else ao_effects[0]

    @dataclass(frozen=True)
    class FrameSettings:
        """The frame-level settings: image size, AO effect and the buffer shown."""

        size: tuple = size_param(DEFAULT_SIZE)
        effect: str = param(default_effect, choices=ao_effects,
                            doc="The AO effect ('none': no AO)")
        view: str = param("composite", choices=view_names(), doc="The buffer shown")

    return FrameSettings


def declare_frame(frame: Frame) -> dict[str, str]:
    """Declare kurv's frame (see the module docstring); every buffer made, by export name."""
    settings: Any = frame.settings  # a frame_settings() class
    ao = frame.effect_named(settings.effect)
    assert isinstance(ao, AOEffect), f"'{settings.effect}' is not an AO effect"
    ao_params = frame.params(ao)
    view = VIEW_BY_NAME[settings.view]

    extras = list(ao.gbuffer_extras(ao_params))
    # The glTF material's emissive colour and baked occlusion, when shown or lit with.
    scene = frame.scene
    composite = frame.params(frame.effect(Composite))
    if "surface" in view.inputs or (view.name == "composite" and scene is not None and (
            scene.has_emissive or composite.baked_ao > 0)):
        extras.append(surface_extra(3 + len(extras)))
    buffers = frame.effect(GBuffer).add(frame, extras)
    with frame.on_behalf_of(ao):  # the AO effect's passes and its blur: its cost
        buffers.update(ao.add(frame, ao_params, buffers))
        if ao_params.blur:
            buffers["ao"] = ao.add_blur(frame, ao_params, buffers)  # shared, or its own
        else:
            buffers["ao"] = buffers["ao_raw"]
    wanted = {*view.inputs, *frame.exports}
    if "curvature" in wanted and "curvature" not in buffers:
        buffers["curvature"] = frame.effect(Curvature).add(frame, buffers)
    if view.name == "composite" and scene is not None and scene.has_blended:
        # glTF alpha BLEND surfaces: after the opaque ones, sorted, over the lit image
        buffers["transparent"] = frame.effect(Transparent).add(frame, buffers, composite)
    frame.effect(Composite).add(frame, view, buffers)
    frame.add_overlays()
    return buffers
