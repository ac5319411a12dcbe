"""Scoring AO effects against the ray-traced reference: what `kurv compare` and the Python API
run.

Renders each effect (or variant, see tools/variants.py) with its `radius` parameter set to the
same world-space radius, traces the reference at that radius (tools/reference.py; cached), and
scores per effect MAE, RMSE, bias, SSIM, the artefact measure, ꟻLIP and the echo measure over
the scored pixels, and
MAE, RMSE and bias per region (engine/reference/metrics.py, engine/reference/regions.py;
docs/quality.md explains the method). With `orbit` views (``--temporal N``) it also renders and
traces the views
1 degree apart around the scene's target and scores each effect's temporal error
(engine/reference/temporal.py). The buffer scored is ``ao``, the effect's final output: the raw
estimator, since the blur is off unless ``--set`` or the variant turns it on.
"""


from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rich.table import Table

from kurv.effects import NO_AO, registry
from kurv.engine.config import SETTINGS
from kurv.engine.errors import KurvError, ParamError, say
from kurv.engine.params import Override
from kurv.engine.reference import MAX_TEMPORAL_VIEWS
from kurv.engine.reference.budget import check_memory, check_rays
from kurv.engine.reference.metrics import evaluate
from kurv.engine.reference.reference_ao import DEFAULT_SPP, ReferenceAO, ReferenceSettings
from kurv.engine.reference.regions import REGIONS, classify
from kurv.engine.reference.temporal import orbit_cameras, temporal_error
from kurv.engine.render.offscreen import OffscreenRenderer
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.printing import markup
from kurv.tools.reference import reference_radius, trace_reference
from kurv.tools.variants import Variant, blur_default

MASK_MISMATCH_WARNING = 0.005  # fraction of covered pixels where GL and rays disagree


@dataclass
class Comparison:
    """The reference, the effects' images and their scores."""

    scene: str
    size: tuple[int, int]
    reference: ReferenceAO
    labels: np.ndarray  # region labels, engine/reference/regions.py
    geometry: np.ndarray  # pixels covered in both the G-buffer and the reference
    images: dict[str, np.ndarray] = field(default_factory=dict)  # variant label -> A
    scores: dict[str, dict] = field(default_factory=dict)  # variant label -> metrics
    orbit: int = 0  # views of the temporal error (0: not measured)

    def __repr__(self) -> str:
        s = self.reference.settings
        w, h = self.size
        return (f"Comparison({Path(self.scene).name} {w}x{h}, radius {s.radius:.4g}, {s.spp} "
                f"spp, {len(self.scores)} effects)")

    def _repr_html_(self) -> str:
        """The score table and the error grid, for notebooks (tools/notebook.py)."""
        from kurv.tools.notebook import comparison_html

        return comparison_html(self)

    def to_json(self) -> dict:
        """The JSON document of `--json`."""
        s = self.reference.settings
        return {"scene": self.scene, "size": list(self.size), "radius": s.radius,
                "spp": s.spp, "weighting": s.weighting, "temporal_views": self.orbit,
                "effects": self.scores}


def compare(offscreen: OffscreenRenderer, scene: SceneFile, variants: list[Variant], *,
            size: tuple[int, int] | None = None, radius: float | None = None,
            spp: int = DEFAULT_SPP, weighting: str = "cosine",
            overrides: Sequence[Override] = (), workers: int | None = None,
            cache: bool = True, progress: bool = True, orbit: int = 0,
            flip: bool = True) -> Comparison:
    """Render every variant, trace the reference and score them (see the module docstring).

    Args:
        offscreen: the renderer (its model cache is reused between calls).
        scene: the scene file (its configuration and camera as they are).
        variants: the effects to score, in order (tools/variants.py).
        size: image size, default the scene's.
        radius: world units; default the rule of tools/reference.py.
        spp: reference rays per pixel.
        weighting: "cosine" or "uniform".
        overrides: ``--set`` values, applied before each variant's own.
        workers: reference threads (default one per core).
        cache: read and store the reference in the on-disk cache.
        progress: show a progress bar while tracing.
        orbit: views of the temporal error (0: none; else at least 2, engine/reference/
            temporal.py); the scores other than ``temporal`` are those of the first view.
        flip: score ꟻLIP (engine/reference/perceptual.py; about a second per effect at
            640x480); False leaves it None.

    Raises:
        KurvError: for a variant, radius or setting that cannot run (before anything renders).
    """
    own = offscreen.stage(scene, size=size, overrides=overrides)  # the scene's effect: its radius
    radius = reference_radius(own, radius)
    settings = ReferenceSettings(radius, spp, weighting)
    settings.check()
    if isinstance(orbit, bool) or not isinstance(orbit, int) or orbit < 0 or orbit == 1:
        raise KurvError(f"the temporal error needs at least 2 views, not {orbit!r}", "orbit")
    if orbit > MAX_TEMPORAL_VIEWS:
        raise KurvError(f"{orbit} views are more than the {MAX_TEMPORAL_VIEWS} the temporal "
                        "error takes (MAX_TEMPORAL_VIEWS; each view traces and keeps its own "
                        "reference)", "orbit")
    view_count = max(orbit, 1)
    check_rays(own.size, spp, view_count, workers)  # before anything renders or traces
    # Kept per view besides the reference: each variant's A, the labels, the scored mask and
    # the depth read back.
    check_memory(own.size, view_count, kept_per_pixel=4 * len(variants) + 1 + 1 + 4)
    runs = {v.name: _overrides(v, overrides, radius) for v in variants}  # all checked first
    base = own.with_config(offscreen.check(
        own.config.with_layer([Override(SETTINGS, "effect", NO_AO)]), own.camera, scene.source))
    # Every variant's configuration, as a value: the frames below render them.
    configs = {v.name: offscreen.check(v.config(base.config, runs[v.name]),
                                       base.camera, scene.source) for v in variants}
    cameras = orbit_cameras(base.camera, view_count)
    views = []  # per view: (reference, labels, geometry, {variant label: A})
    for camera in cameras:
        view = base.with_camera(camera)
        depth = offscreen.render(view, ("depth",)).arrays["depth"]
        reference = trace_reference(view, settings, workers=workers, cache=cache,
                                    progress=progress)
        geometry = reference.hits.mask & (depth > 0)
        mismatch = np.count_nonzero(reference.hits.mask != (depth > 0))
        if mismatch > MASK_MISMATCH_WARNING * max(1, int(np.count_nonzero(geometry))):
            say(f"kurv: warning: rasterised and ray-traced coverage differ on {mismatch} "
                "pixels", stderr=True)
        labels = classify(reference.hits, camera, base.size, radius)
        labels[~geometry] = 0
        images = {}
        for v in variants:
            images[v.name] = offscreen.render(view.with_config(configs[v.name]),
                                              ("ao",)).arrays["ao"]
        views.append((reference, labels, geometry, images))
    reference, labels, geometry, images = views[0]
    result = Comparison(scene.name, base.size, reference, labels, geometry,
                        orbit=orbit if orbit >= 2 else 0)
    for v in variants:
        result.images[v.name] = images[v.name]
        scores = evaluate(images[v.name], reference.ao, labels, geometry, flip=flip)
        scores["temporal"] = None
        if result.orbit:
            scores["temporal"] = temporal_error(
                [view[3][v.name] for view in views], [view[0].ao for view in views],
                [view[0].hits for view in views], cameras, [view[1] > 0 for view in views],
                base.size)
        result.scores[v.name] = scores
    return result


def _overrides(variant: Variant, overrides: Sequence[Override],
               radius: float) -> list[Override]:
    """What a variant renders with: blur off unless asked (tools/variants.py `blur_default`),
    --set, the variant's values, then the common radius."""
    if variant.effect == NO_AO:
        return list(overrides)
    if variant.sets("radius"):
        raise KurvError(f"'{variant.name}' sets the radius; compare gives every effect the "
                        "same one (use --radius)", "--effects")
    cls = registry()[variant.effect]
    own = [*blur_default(variant, overrides), *overrides, *variant.overrides,
           Override(variant.effect, "radius", radius)]
    params = cls.Params()
    for o in own:
        if o.owner == variant.effect:
            try:
                params = o.apply(params, f"{o.owner}.")
            except ParamError as err:
                raise KurvError(err.message, "--radius" if o.name == "radius" else "--set") \
                    from None
    return own


def score_tables(result: Comparison) -> list[Table]:
    """The scores as rich tables: overall, and per region (one row per effect in each)."""
    ref = result.reference
    s = ref.settings
    how = ("read from the cache" if ref.cached else
           f"traced in {ref.seconds:.1f} s, {ref.rays_per_second / 1e6:.1f} Mrays/s")
    overall = Table(
        title=f"{markup(result.scene)} {result.size[0]}x{result.size[1]}: AO error against the "
        f"reference (radius {s.radius:g}, {s.spp} spp, {s.weighting})",
        caption=f"{np.count_nonzero(result.labels)} pixels scored; reference mean A "
        f"{_mean(ref.ao, result.labels > 0)}, {how}. Bias > 0: too much occlusion.")
    counts = ", ".join(f"{name} {np.count_nonzero(result.labels == i + 1)}"
                       for i, name in enumerate(REGIONS))
    regions = Table(title="per region: MAE and bias", caption=f"pixels: {counts}")
    for table in (overall, regions):
        table.add_column("effect", style="bold", no_wrap=True)
    columns = ["MAE", "RMSE", "bias", "SSIM", "artefact", "FLIP", "echo"]
    if result.orbit:
        columns.append("temporal")
        overall.caption = f"{overall.caption} Temporal error over {result.orbit} views 1° apart."
    for column in columns:
        overall.add_column(column, justify="right")
    for name in REGIONS:
        regions.add_column(f"{name} MAE", justify="right")
        regions.add_column(f"{name} bias", justify="right")
    for label, m in result.scores.items():
        cells = [_fmt(m["mae"]), _fmt(m["rmse"]), _fmt(m["bias"], signed=True),
                 _fmt(m["ssim"]), _fmt(m["artefact"]), _fmt(m["flip"]), _fmt(m["echo"])]
        if result.orbit:
            cells.append(_fmt(m["temporal"]))
        overall.add_row(markup(label), *cells)
        regions.add_row(markup(label), *(_fmt(m["regions"][r][k], signed=k == "bias")
                                 for r in REGIONS for k in ("mae", "bias")))
    if not result.scores:
        overall.add_row("(no AO effect in this build)", *("-" for _ in columns))
        return [overall]
    return [overall, regions]


def _fmt(value: float | None, signed: bool = False) -> str:
    if value is None:
        return "-"
    return f"{value:+.4f}" if signed else f"{value:.4f}"


def _mean(values: np.ndarray, mask: np.ndarray) -> str:
    return f"{values[mask].mean():.4f}" if mask.any() else "-"
