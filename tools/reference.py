"""The ray-traced reference for the tools: its radius rule, and computing it with a progress bar.

Shared by `kurv compare` and `kurv render --aov reference=PATH.npy`. The reference is traced from
exactly what a `Stage` (engine/render/offscreen.py) draws: its model in its pose, its camera
and its size.

Radius rule, when none is given: the radius the selected AO effect runs with
(effects/frame_settings.py `ao_radius`: its own ``radius`` when set, else the frame's
``radius``, whose "auto" is a fraction of the model's bounding-sphere radius), so the reference
and the effect always agree. With no AO effect (``none``) the frame's ``radius`` alone decides.
"""

from __future__ import annotations

import math

from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

from kurv.effects.frame_settings import ao_radius
from kurv.engine.errors import ParamError
from kurv.engine.reference.reference_ao import ReferenceAO, ReferenceSettings, compute_reference
from kurv.engine.reference.reference_cache import ReferenceCache
from kurv.engine.render.offscreen import Stage

MAX_RADIUS_SCALE = 1e6  # a given radius, at most this many times the model's bounding radius


def reference_radius(stage: Stage, given: float | None = None) -> float:
    """The radius to trace with, world units: `given`, else the rule in the module docstring.

    Raises:
        ParamError: (source ``radius``) for a given radius that is not a positive number or is
            more than `MAX_RADIUS_SCALE` times the model's bounding radius: a ray that long
            already reaches everything, and 1e300 overflowed the float32 arithmetic of the
            effects and the rays.
    """
    bound = stage.model.rest_radius
    if given is None:
        return ao_radius(stage.config, bound)
    if not (math.isfinite(given) and given > 0):
        raise ParamError(f"{given:g} is not a radius: give a positive number of world units",
                         "radius")
    if given > MAX_RADIUS_SCALE * bound:
        raise ParamError(f"{given:g} is more than {MAX_RADIUS_SCALE:g} times the model's "
                         f"bounding radius ({bound:.4g}, MAX_RADIUS_SCALE): every ray that long "
                         "reaches the whole model; give a radius on the model's scale",
                         "radius")
    return given


def trace_reference(stage: Stage, settings: ReferenceSettings, *,
                    workers: int | None = None, cache: bool = True,
                    progress: bool = True) -> ReferenceAO:
    """The reference of `stage`: its model in its pose, from its camera, at its size (cached
    on disk).

    Raises:
        ParamError: for bad settings.
    """
    columns = (TextColumn("[progress.description]{task.description}"), BarColumn(),
               TextColumn("{task.percentage:>3.0f}%"), TimeRemainingColumn())
    with Progress(*columns, transient=True, disable=not progress) as bar:
        task = bar.add_task(f"tracing the reference ({settings.spp} rays per pixel)", total=None)
        return compute_reference(
            stage.posed(), stage.camera, stage.size, settings,
            workers=workers, cache=ReferenceCache() if cache else None,
            on_chunk=lambda done, total: bar.update(task, completed=done, total=total))
