"""kurv's frame-level settings (size, AO effect, AO radius, view, AO resolution) and the one
radius rule.

`frame_settings` declares the settings a scene file's top-level keys, ``--size``, ``--effect``,
``--radius`` and ``--view`` and the demo's selectors set; `ao_radius` is the rule that turns the
frame's radius and an effect's own into the world-space radius an AO effect runs with, asked by
the recipe (effects/recipe.py), the reference, the reports and the Python API alike.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cache

from kurv.effects.composite import view_names
from kurv.effects.half_resolution import RESOLUTIONS
from kurv.engine.config import FrameConfig, size_param
from kurv.engine.params import param

DEFAULT_SIZE = (1280, 960)
DEFAULT_EFFECT = "curvature_ao"  # the heart of kurv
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
        """The frame-level settings: image size, AO effect, AO radius, the buffer shown and the
        AO's resolution."""

        size: tuple = size_param(DEFAULT_SIZE)
        effect: str = param(default_effect, choices=ao_effects,
                            doc="The AO effect ('none': no AO); with presets in brackets, "
                            "e.g. curvature_ao[high], also the values they set")
        radius: float | str = param(
            "auto", 0.0, None, lo_open=True, choices=("auto",), number=True,
            unit="world units",
            doc=f"AO radius of every AO effect and of the reference: auto = {AUTO_RADIUS:g} x "
            "the scene's bounding-sphere radius, or a length in world units (an effect's own "
            "radius, when set, wins)")
        view: str = param("composite", choices=view_names(), doc="The buffer shown")
        ao_resolution: str = param(
            "full", choices=RESOLUTIONS,
            doc="Resolution of every AO effect: full, or half (a quarter of the pixels, a "
            "point-sampled half-size G-buffer, a depth-aware upsample; "
            "effects/half_resolution.py)")

    return FrameSettings


def ao_radius(config: FrameConfig, scene_radius: float, effect: str | None = None) -> float:
    """The AO radius, in world units, that `effect` (default: the frame's AO effect) runs with.

    The effect's own ``radius`` when it is set, else the frame's ``radius``: a length in
    world units, or "auto" = `AUTO_RADIUS` times `scene_radius` (the bounding-sphere radius of
    the scene in the pose it was loaded in, `Scene.rest_radius`, world units: an animation does
    not change it). The ray-traced reference uses the same rule (tools/reference.py).
    """
    own = config.of(effect or config.settings.effect).radius
    if own is not None:
        return float(own)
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
