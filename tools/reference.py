"""The ray-traced reference for the tools: its radius rule, and computing it with a progress bar.

Shared by `kurv compare` and `kurv render --aov reference=PATH.npy`. The reference is traced from
exactly what an `OffscreenRenderer` is configured to draw (its model, camera and size).

Radius rule, when none is given: the `radius` parameter of the selected AO effect (after the
scene file's table and ``--set``), or, when no AO effect is selected, `FALLBACK_RADIUS` times the
radius of the model's bounding sphere.
"""

from __future__ import annotations

from rich.progress import BarColumn, Progress, TextColumn, TimeRemainingColumn

from kurv.engine.errors import KurvError
from kurv.engine.reference.reference_ao import ReferenceAO, ReferenceSettings, compute_reference
from kurv.engine.reference.reference_cache import ReferenceCache
from kurv.engine.render.frame import NO_EFFECT
from kurv.engine.render.offscreen import OffscreenRenderer

FALLBACK_RADIUS = 0.05


def effect_radius(offscreen: OffscreenRenderer, effect: str) -> float | None:
    """The current `radius` parameter of `effect`, or None if it has none."""
    if effect == NO_EFFECT:
        return None
    value = getattr(offscreen.renderer.effects[effect].params, "radius", None)
    return None if value is None else float(value)


def reference_radius(offscreen: OffscreenRenderer, given: float | None = None) -> float:
    """The radius to trace with: `given`, else the rule in the module docstring."""
    if given is not None:
        return given
    radius = effect_radius(offscreen, offscreen.renderer.settings.effect)
    if radius is None:
        radius = FALLBACK_RADIUS * offscreen.renderer.scene.scene.radius
    return radius


def trace_reference(offscreen: OffscreenRenderer, settings: ReferenceSettings, *,
                    workers: int | None = None, cache: bool = True,
                    progress: bool = True) -> ReferenceAO:
    """The reference for the renderer's current model, camera and size (cached on disk).

    Raises:
        ParamError: for bad settings. KurvError: for an unconfigured renderer.
    """
    if offscreen.renderer.scene is None or offscreen.camera is None:
        raise KurvError("nothing to trace: the renderer has no scene yet")
    columns = (TextColumn("[progress.description]{task.description}"), BarColumn(),
               TextColumn("{task.percentage:>3.0f}%"), TimeRemainingColumn())
    with Progress(*columns, transient=True, disable=not progress) as bar:
        task = bar.add_task(f"tracing the reference ({settings.spp} rays per pixel)", total=None)
        return compute_reference(
            offscreen.renderer.scene.scene, offscreen.camera, offscreen.size, settings,
            workers=workers, cache=ReferenceCache() if cache else None,
            on_chunk=lambda done, total: bar.update(task, completed=done, total=total))
