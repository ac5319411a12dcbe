"""kurv's frame recipe: the one function that declares every frame (its settings are in
effects/frame_settings.py).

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

import dataclasses
from typing import Any

from kurv.effects.base import AOEffect
from kurv.effects.composite import VIEW_BY_NAME, Composite
from kurv.effects.curvature import Curvature
from kurv.effects.frame_settings import ao_radius
from kurv.effects.gbuffer import GBuffer, surface_extra
from kurv.effects.transparent import Transparent
from kurv.engine.render.frame_declaration import Frame

# What a frame can hand back for reading (``kurv render --aov NAME=...``, the Python API).
EXPORTS = ("depth", "normal", "albedo", "curvature", "ao_raw", "ao")


def declare_frame(frame: Frame) -> dict[str, str]:
    """Declare kurv's frame (see the module docstring); every buffer made, by export name."""
    settings: Any = frame.settings  # a frame_settings() class
    ao = frame.effect_named(settings.effect)
    assert isinstance(ao, AOEffect), f"'{settings.effect}' is not an AO effect"
    # The effect is handed its parameters with the radius resolved (its own, else the frame's).
    scene_radius = frame.scene.model.rest_radius if frame.scene is not None else 1.0
    ao_params = dataclasses.replace(frame.params(ao),
                                    radius=ao_radius(frame.config, scene_radius))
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
