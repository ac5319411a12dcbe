"""kurv's frame: the settings every frame is configured by, and the recipe that declares it.

The recipe is one linear function in the shape of Frostbite's FrameGraph and Granite's effect
functions ("graph + inputs -> output handles"): each step is an effect adding its passes to the
frame's graph and returning the names of what it wrote, and the next step is handed those names.
Nothing is pulled on demand: the order below is the order of the frame, and the graph culls
what no later pass, export or output reads (an AO effect behind the ``normal`` view, say).

    gbuffer(extras the AO effect asks for)  -> depth, normal, albedo, zbuffer [, extras]
    the AO effect (``none`` writes A = 0)    -> ao_raw [, curvature]
    temporal accumulation, if ``accumulate`` -> ao_raw (the accumulated A, and its history)
                                             (the G-buffer writes ``motion`` for it when the
                                             scene animates)
    its blur, if its ``blur`` is on          -> ao        (else ao is ao_raw; the shared
                                                           blur unless it has its own)
    curvature, if shown or exported and not made yet
    transparent, if the view is composite and the scene has glTF alpha BLEND surfaces
    composite(view)                          -> screen
    overlays (the demo's UI)                 -> screen
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from functools import cache
from typing import Any

from kurv.effects.base import AOEffect
from kurv.effects.composite import VIEW_BY_NAME, Composite, view_names
from kurv.effects.curvature import Curvature
from kurv.effects.gbuffer import GBuffer, motion_extra, surface_extra
from kurv.effects.temporal import TemporalAccumulation
from kurv.effects.transparent import Transparent
from kurv.engine.params import param
from kurv.engine.render.config import FrameConfig, size_param
from kurv.engine.render.frame import Frame

DEFAULT_SIZE = (1280, 960)
DEFAULT_EFFECT = "curvature_ao"  # the heart of kurv
# What a frame can hand back for reading (``kurv render --aov NAME=...``, the Python API).
EXPORTS = ("depth", "normal", "albedo", "curvature", "ao_raw", "ao", "motion")
# radius = "auto": this fraction of the scene's bounding-sphere radius (half the diagonal of its
# bounding box). Chosen by looking at the shipped models and the Khronos samples rendered with
# every effect at 2-10 %: docs/scene-format.md ("radius") says why 5 %.
AUTO_RADIUS = 0.05
# A radius below this fraction of the bounding radius is under a pixel of a fitted view at the
# default size (the model spans ~1000 px, a pixel is ~2e-3 of it): a warning, not an error.
TINY_RADIUS = 1e-3


@cache
def frame_settings(ao_effects: tuple[str, ...]) -> type:
    """The frame-level settings of a pipeline whose AO effects are `ao_effects` (the choices of
    ``effect``): a scene file's top-level keys; ``--size``, ``--effect`` and ``--view`` on the
    command line; the demo's selectors."""
    default_effect = DEFAULT_EFFECT if DEFAULT_EFFECT in ao_effects else ao_effects[0]

    @dataclass(frozen=True)
    class FrameSettings:
        """The frame-level settings: image size, AO effect, AO radius and the buffer shown."""

        size: tuple = size_param(DEFAULT_SIZE)
        effect: str = param(default_effect, choices=ao_effects,
                            doc="The AO effect ('none': no AO)")
        radius: float | str = param(
            "auto", 0.0, None, lo_open=True, choices=("auto",), number=True,
            unit="world units",
            doc=f"AO radius of every AO effect and of the reference: auto = {AUTO_RADIUS:g} x "
            "the scene's bounding-sphere radius, or a length in world units (an effect's own "
            "radius, when set, wins)")
        view: str = param("composite", choices=view_names(), doc="The buffer shown")

    return FrameSettings


def ao_radius(config: FrameConfig, scene_radius: float, effect: str | None = None) -> float:
    """The AO radius, in world units, that `effect` (default: the frame's AO effect) runs with.

    The effect's own ``radius`` when it is set (> 0), else the frame's ``radius``: a length in
    world units, or "auto" = `AUTO_RADIUS` times `scene_radius` (the bounding-sphere radius of
    the scene in the pose it was loaded in, `Scene.rest_radius`, world units: an animation does
    not change it). The ray-traced reference uses the same rule (tools/reference.py).
    """
    own = float(config.of(effect or config.settings.effect).radius)
    if own > 0:
        return own
    frame = config.settings.radius
    return AUTO_RADIUS * scene_radius if frame == "auto" else float(frame)


def radius_warning(radius: float, scene_radius: float) -> str | None:
    """A warning when `radius` is tiny for a scene of bounding radius `scene_radius` (both world
    units): the AO would be invisible. None when it is fine."""
    if scene_radius > 0 and radius < TINY_RADIUS * scene_radius:
        return (f"the AO radius {radius:g} world units is {radius / scene_radius:.1e} of the "
                f"scene's bounding radius {scene_radius:g}: smaller than a pixel, so the AO is "
                "invisible (radius = \"auto\" scales with the scene)")
    return None


def declare_frame(frame: Frame) -> dict[str, str]:
    """Declare kurv's frame (see the module docstring); every buffer made, by export name."""
    settings: Any = frame.settings  # a frame_settings() class
    ao = frame.effect_named(settings.effect)
    assert isinstance(ao, AOEffect), f"'{settings.effect}' is not an AO effect"
    # The effect is handed its parameters with the radius resolved (its own, else the frame's).
    scene_radius = frame.scene.scene.rest_radius if frame.scene is not None else 1.0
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
    # Motion vectors only when read: exported, or accumulated over a scene that moves (a
    # static scene's accumulation computes the camera's motion from the depth itself).
    if "motion" in frame.exports or (ao_params.accumulate and scene is not None
                                     and scene.scene.animation is not None):
        extras.append(motion_extra(3 + len(extras)))
    buffers = frame.effect(GBuffer).add(frame, extras)
    with frame.on_behalf_of(ao):  # the AO effect's passes and its blur: its cost
        buffers.update(ao.add(frame, ao_params, buffers))
        if ao_params.accumulate:
            buffers["ao_raw"] = frame.effect(TemporalAccumulation).add(frame, ao.name, buffers)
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
