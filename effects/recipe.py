"""kurv's frame recipe: the one function that declares every frame (its settings are in
effects/frame_settings.py).

The recipe is one linear function in the shape of Frostbite's FrameGraph and Granite's effect
functions ("graph + inputs -> output handles"): each step is an effect adding its passes to the
frame's graph and returning the names of what it wrote, and the next step is handed those names
(the G-buffer's as one typed `GBuffer`, effects/gbuffer.py).
Nothing is pulled on demand: the order below is the order of the frame, and the graph culls
what no later pass, export or output reads (an AO effect behind the ``normal`` view, say).

    gbuffer(what the later passes read,     -> zbuffer [, depth, normal, albedo, extras]
            extras the AO effect asks for)
    [ao_resolution = half: ao_downsample     -> the same at half size]
    the AO effect (``none`` writes A = 0)    -> ao_raw [, curvature]
    temporal accumulation, if ``accumulate`` -> ao_raw (the accumulated A, and its history;
                                                full resolution only; the G-buffer writes
                                                ``motion`` for it when the scene animates)
    its blur, if its ``blur`` is on          -> ao        (else ao is ao_raw; the shared
                                                           blur unless it has its own)
    [ao_resolution = half: ao_upsample       -> ao (and ao_raw, if read) at full size]
    curvature, if shown or exported and not made yet
    transparent, if the view is composite and the scene has glTF alpha BLEND surfaces
    composite(view)                          -> screen
    overlays (the demo's UI)                 -> screen
"""

from __future__ import annotations

import dataclasses
from typing import Any

from kurv.effects.base import AOEffect
from kurv.effects.composite import VIEW_BY_NAME, Composite, key_light
from kurv.effects.curvature import Curvature
from kurv.effects.frame_settings import ao_radius
from kurv.effects.gbuffer import (
    INPUTS,
    MOTION_EXTRA,
    SURFACE_EXTRA,
    GBuffer,
    GBufferExtra,
    GBufferInput,
    GBufferPass,
)
from kurv.effects.half_resolution import HalfResolution
from kurv.effects.none import NoAO
from kurv.effects.temporal import TemporalAccumulation
from kurv.effects.transparent import Transparent
from kurv.engine.render.frame_declaration import Frame

# What a frame can hand back for reading (``kurv render --aov NAME=...``, the Python API).
EXPORTS = ("depth", "normal", "albedo", "curvature", "ao_raw", "ao", "motion")


def gbuffer_inputs(ao: AOEffect[Any], ao_params: Any, wanted: set[str],
                   extras: list[GBufferExtra]) -> set[GBufferInput]:
    """What the frame's passes read of the G-buffer (effects/gbuffer.py `INPUTS`): the AO
    effect's and its blur's, the view's and the exports' (`wanted`: buffer names), and the
    curvature pass's when the curvature is wanted and no extra writes it."""
    inputs = set(ao.gbuffer_inputs(ao_params))
    if ao_params.blur:
        inputs.update(ao.blur_inputs(ao_params))
    inputs.update(name for name in INPUTS if name in wanted)  # depth, normal, albedo
    if "curvature" in wanted and not any(e.name == "curvature" for e in extras):
        inputs.add("normal_depth")  # the curvature pass's estimator
    return inputs


def _add_half_resolution(frame: Frame, ao: AOEffect[Any], ao_params: Any,
                         gbuffer: GBuffer) -> dict[str, str]:
    """The AO effect and its blur at half size between the downsample and the upsamples
    (effects/half_resolution.py); the full-size buffers made, by name."""
    resolution = frame.effect(HalfResolution)
    small = resolution.downsample(frame, gbuffer, ao.gbuffer_inputs(ao_params))
    raw = ao.add(frame, ao_params, small).ao_raw  # a curvature on the way is half size: not shown
    out: dict[str, str] = {}
    blurred = ao.add_blur(frame, ao_params, raw, small) if ao_params.blur else raw
    out["ao"] = resolution.upsample(frame, blurred, small, gbuffer, "ao_full")
    # The raw AO's own upsample, only when shown or exported (else the graph culls it).
    out["ao_raw"] = (resolution.upsample(frame, raw, small, gbuffer, "ao_raw_full")
                     if ao_params.blur else out["ao"])
    return out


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
        extras.append(SURFACE_EXTRA)
    # Motion vectors only when read: exported, or accumulated over a scene that moves (a
    # static scene's accumulation computes the camera's motion from the depth itself).
    if "motion" in frame.exports or (ao_params.accumulate and scene is not None
                                     and scene.model.animation is not None):
        extras.append(MOTION_EXTRA)
    wanted = {*view.inputs, *frame.exports}
    # Half resolution: every AO effect but "none" (which only clears) that reads no G-buffer
    # extra of its own (those are made while rasterising, at full size; the composite's extras,
    # the surface and motion targets, stay full size and are not the AO's).
    # The temporal accumulation runs at full resolution (its history is the frame's size).
    half = (settings.ao_resolution == "half" and not isinstance(ao, NoAO)
            and not ao.gbuffer_extras(ao_params) and not ao_params.accumulate)
    inputs = gbuffer_inputs(ao, ao_params, wanted, extras)
    if half or ao_params.accumulate:
        inputs.add("depth")  # the upsample's guide; the accumulation's disocclusion test
    gbuffer = frame.effect(GBufferPass).add(frame, inputs, extras,
                                            light_dir=key_light(composite),
                                            ao_normal_map=ao_params.normal_map)
    buffers = gbuffer.by_name()  # the frame's buffers by export name, from here on
    with frame.on_behalf_of(ao):  # the AO effect's passes and its blur: its cost
        if half:
            buffers.update(_add_half_resolution(frame, ao, ao_params, gbuffer))
        else:
            buffers.update(ao.add(frame, ao_params, gbuffer).by_name())
            if ao_params.accumulate:
                buffers["ao_raw"] = frame.effect(TemporalAccumulation).add(
                    frame, ao.name, buffers["ao_raw"], gbuffer)
            if ao_params.blur:  # the shared blur, or its own
                buffers["ao"] = ao.add_blur(frame, ao_params, buffers["ao_raw"], gbuffer)
            else:
                buffers["ao"] = buffers["ao_raw"]
    if "curvature" in wanted and "curvature" not in buffers:
        buffers["curvature"] = frame.effect(Curvature).add(frame, gbuffer)
    if view.name == "composite" and scene is not None and scene.has_blended:
        # glTF alpha BLEND surfaces: after the opaque ones, sorted, over the lit image
        buffers["transparent"] = frame.effect(Transparent).add(frame, gbuffer, composite)
    frame.effect(Composite).add(frame, view, buffers, gbuffer,
                                occluded=not isinstance(ao, NoAO))
    frame.add_overlays()
    return buffers
