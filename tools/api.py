"""kurv as a Python library, for notebooks and scripts: open a scene, choose the effect, its
parameters and the camera, render images and numpy arrays, profile and compare.

    import kurv

    with kurv.open("scenes/bunny.toml", effect="ssao", size=(640, 480)) as scene:
        ao = scene.render("ao")               # float32 (480, 640): occlusion A, 0 = open
        image = scene.render()                # kurv.Image: uint8 RGB; a notebook shows it
        scene.set(orbit=(120, 20), params={"ssao": {"samples": 32}})
        image.save("bunny.png")

A `Session` owns one `OffscreenRenderer` and with it every GL object (its own headless
context included); ``with`` or `close()` frees them (a session dropped without it is freed
by its finalizer, with a ResourceWarning). A session belongs to the thread that made it, and a
GL error inside any call is a `KurvError` after which it can be used again
(tools/session_guard.py). What it puts over the scene file is one value, a
`SessionLayer`: the typed values of its `set` calls, in order and checked by the same code as
the command line's (the frame settings `size`, `effect`, `radius`, `view`; ``--set`` texts,
`overrides`, parsed here; parameter values, `params`), the camera (`camera`, `orbit`,
`camera_from_file`) over the scene's ``[camera]``, and the pose's `time`. The scene under the
layer is prepared into a `Stage` (engine/render/offscreen.py: model, pose, configuration,
camera) whenever either changes, and every frame renders that value; the layer stays when
another scene is opened. Every error caused by input is a
`KurvError` carrying the one line the ``kurv`` command prints (after ``kurv: ``); notes and
warnings go to `report` (by default printed to stderr as the command does).

It lives in tools/, the top layer, because it drives the effects (the pipeline, the frame
settings, the radius rule) and the engine, which must not know it; `kurv/__init__.py` re-exports
it lazily (PEP 562 ``__getattr__``), so ``import kurv`` loads no GL, numpy or model code. The
``kurv`` command's render, profile and compare are thin layers over it (tools/commands/render.py,
tools/commands/profile.py, tools/commands/compare.py parse their options and call it).
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
from collections.abc import Callable, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from kurv.effects import ao_effect_names, default_config, pipeline
from kurv.effects.frame_settings import AUTO_RADIUS, ao_radius, radius_warning
from kurv.engine.config import SETTINGS, FrameConfig, parse_size
from kurv.engine.errors import KurvError, ParamError, named_as, say
from kurv.engine.params import Override, to_dict
from kurv.engine.scene.camera import Camera
from kurv.tools.options import TURNTABLE_SECONDS, default_scene, parse_override
from kurv.tools.session_guard import ThreadBinding, finalize, guarded, guarded_iter

REFERENCE = "reference"  # the ray-traced reference AO (tools/reference.py), not a GL buffer
IMAGE = "image"  # the composite: what `render()` gives without an AOV
CLIP_FIT_POSES = 16  # poses a sequence's fitted camera frames (spread over its frames)
CLIP_FIT_POINTS = 5_000  # vertices of each
PRESET_SOURCE = "effect"  # where the values of the presets named with an effect come from


def _stderr(line: str) -> None:
    say(f"kurv: {line}", stderr=True)


@dataclass(frozen=True)
class Image:
    """A rendered image: (h, w, 3) uint8 RGB, row 0 at the top. Jupyter shows it by itself
    (`_repr_png_`); ``numpy.asarray(image)`` is the array; its repr is one line (size, effect,
    radius)."""

    array: np.ndarray
    effect: str = ""  # the AO effect it was rendered with, when known
    radius: float | None = None  # its AO radius, world units

    def __repr__(self) -> str:
        w, h = self.size
        return f"Image({w}x{h}{_what(self.effect, self.radius)})"

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) in pixels."""
        return self.array.shape[1], self.array.shape[0]

    def __array__(self, dtype: Any = None, copy: Any = None) -> np.ndarray:
        return self.array if dtype is None else self.array.astype(dtype)

    def png(self) -> bytes:
        """The image encoded as PNG."""
        from PIL import Image as PILImage

        out = io.BytesIO()
        PILImage.fromarray(self.array).save(out, format="PNG")
        return out.getvalue()

    def _repr_png_(self) -> bytes:
        return self.png()

    def save(self, path: str | Path) -> Path:
        """Write the image as PNG (atomically: complete or not at all); the path written."""
        from kurv.engine.output import write_png

        write_png(path, self.array)
        return Path(path)


def _what(effect: str, radius: float | None) -> str:
    """``, ssao, radius 0.2`` for a repr (``, none`` without AO; nothing when unknown)."""
    from kurv.effects import NO_AO

    if not effect:
        return ""
    if effect == NO_AO or radius is None:
        return f", {effect}"
    return f", {effect}, radius {radius:.4g}"


class Frames(list):
    """The images of a turntable or a clip (a list of `Image`): Jupyter shows them as an
    animated GIF (`frame_ms` each); its repr is one line."""

    def __init__(self, images: Any = (), frame_ms: float = 100.0):
        super().__init__(images)
        self.frame_ms = frame_ms

    def __repr__(self) -> str:
        if not self:
            return "Frames(0)"
        first = self[0]
        w, h = first.size
        return f"Frames({len(self)} x {w}x{h}{_what(first.effect, first.radius)})"

    def _repr_html_(self) -> str:
        from kurv.tools.notebook import gif_bytes, img_tag

        if not self:
            return "<p>no frames</p>"
        return img_tag("image/gif", gif_bytes([i.array for i in self], self.frame_ms),
                       repr(self))


@dataclass
class Shot:
    """One rendered frame: the image, the buffers asked for and what made them."""

    image: Image
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    camera: Camera | None = None
    effect: str = ""
    radius: float = 0.0  # the AO radius used, world units
    radius_from: str = ""  # where it came from, e.g. "auto: 0.04 x bounding radius 1.18"

    def __repr__(self) -> str:
        w, h = self.image.size
        arrays = f", arrays {', '.join(self.arrays)}" if self.arrays else ""
        return f"Shot({w}x{h}{_what(self.effect, self.radius)}{arrays})"

    def describe(self) -> str:
        """``ssao, radius 0.0473 world units (auto: 0.04 x bounding radius 1.18)``: the effect
        and the radius it ran with, for log lines (``none``: no AO, no radius)."""
        from kurv.effects import NO_AO

        if self.effect == NO_AO:
            return f"{self.effect}: no AO"
        return f"{self.effect}, radius {self.radius:.4g} world units ({self.radius_from})"


@dataclass
class Profile:
    """A `Session.profile` result: `report` is the JSON document of ``kurv profile --json``
    (docs/performance.md), `run` the measurements it was made from. Jupyter shows its table and
    plot; its repr is one line."""

    report: dict[str, Any]
    run: Any  # tools/profile_report.py ProfileRun

    def __repr__(self) -> str:
        doc = self.report
        w, h = doc["size"]
        return (f"Profile({Path(doc['scene']).name} {w}x{h}, {len(doc['effects'])} effects, "
                f"{doc['frames']} frames)")

    def _repr_html_(self) -> str:
        from kurv.tools.notebook import profile_html

        return profile_html(self.report)


@dataclass(frozen=True)
class SessionLayer:
    """What a session puts over the scene file, as one value: the typed values of its `set`
    calls in order (a later one wins), each with where it came from (``"settings"``,
    ``"effect"`` for the values of the presets an effect was chosen with, ``"--set"``,
    ``"params"``), the ``[camera]`` keys over the scene's (with the name their errors carry)
    and the pose's time."""

    values: tuple[tuple[str, Override], ...] = ()
    camera: Mapping[str, Any] = field(default_factory=dict)
    camera_source: str = "camera"
    time: float | None = None  # the pose of an animated model, seconds (None: the scene's)

    def then(self, values: tuple[tuple[str, Override], ...],
             camera: tuple[Mapping[str, Any], str] | None = None,
             time: float | None = None) -> SessionLayer:
        """This layer with `values` after its own, `camera` (keys, source) replacing its camera
        keys and `time` its time (None: kept)."""
        keys, source = camera if camera is not None else (self.camera, self.camera_source)
        kept = self.values
        if any(o.owner == SETTINGS and o.name == "effect" for _, o in values):
            # a new effect choice replaces the values of the last one's presets
            kept = tuple(v for v in kept if v[0] != PRESET_SOURCE)
        return SessionLayer(kept + values, keys, source, self.time if time is None else time)

    def settings(self) -> list[Override]:
        """The frame settings set (owner ``frame``)."""
        return [o for _, o in self.values if o.owner == SETTINGS]

    def params(self) -> list[Override]:
        """The effect parameters set (the settings go into the scene, `over`)."""
        return [o for _, o in self.values if o.owner != SETTINGS]

    def sets(self, name: str) -> bool:
        """Whether a frame setting `name` was set."""
        return any(o.name == name for o in self.settings())

    def over(self, scene: Any) -> Any:
        """`scene` (a SceneFile) with the camera keys and the settings on top (the parameters
        stay overrides, so that profile and compare can tell what was set)."""
        try:
            scene = scene.with_camera(self.camera)
        except ParamError as err:
            raise ParamError(err.message.removeprefix("camera: "), self.camera_source) \
                from None
        return scene.with_config(scene.config.with_layer(self.settings()))


class Session:
    """A scene being rendered: see the module docstring. Usually made by `kurv.open`.

    It keeps the scene file as read, one `SessionLayer` over it, and the `Stage` (engine/
    render/offscreen.py) the two make: the model, its pose, the configuration and the camera
    the next frame renders, a value prepared again whenever the file or the layer changes.

    Args:
        report: called with each note or warning line (default: printed to stderr).
        ctx: a moderngl context to draw in, which the caller keeps owning (default: the
            session makes a headless one and releases it in `close`).
    """

    def __init__(self, *, report: Callable[[str], None] | None = None, ctx: Any = None):
        self.report = report or _stderr
        self._ctx = ctx
        self._layer = SessionLayer()
        self._scene: Any = None  # the SceneFile as read
        self._stage: Any = None  # what the next frame renders: the scene under the layer
        self._offscreen: Any = None
        self._closed = False
        self._thread = ThreadBinding()  # tools/session_guard.py: every call checks it

    def __del__(self) -> None:
        finalize(self)  # an unclosed session: released, with a ResourceWarning

    # -- ownership ---------------------------------------------------------------------------

    def __enter__(self) -> Session:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    @guarded
    def close(self) -> None:
        """Free every GL object of this session (and its context). Idempotent; a closed
        session renders no more."""
        if self._offscreen is not None:
            self._offscreen.close()
            self._offscreen = None
        self._closed = True

    @property
    def closed(self) -> bool:
        """Whether `close` was called."""
        return self._closed

    @property
    @guarded
    def offscreen(self) -> Any:
        """The `OffscreenRenderer` (made on first use: a headless EGL context)."""
        if self._closed:
            raise KurvError("this session is closed")
        if self._offscreen is None:
            from kurv.engine.render.offscreen import OffscreenRenderer

            self._offscreen = OffscreenRenderer(pipeline(), self._ctx)
        return self._offscreen

    # -- what to render ----------------------------------------------------------------------

    @guarded
    def open(self, scene: str | Path | None = None) -> Session:
        """Show a scene file (``.toml``) or a model file (fitted camera); None: the bundled
        default scene. The session's settings, parameters and camera stay on top."""
        from kurv.engine.scene.scene_file import SceneFile

        loaded = SceneFile.load(Path(scene) if scene is not None else default_scene(),
                                default_config())
        self._stage = self._prepare(loaded, self._layer)
        self._scene = loaded
        for warning in self._stage.model.warnings:  # what the loader skipped or fixed
            self.report(f"warning: {KurvError(warning, loaded.model)}")  # escaped, cut
        return self

    @guarded
    def set(self, *, size: tuple[int, int] | str | None = None, effect: str | None = None,
            radius: float | str | None = None, view: str | None = None,
            ao_resolution: str | None = None,
            params: Mapping[str, Mapping[str, Any]] | None = None,
            overrides: Iterable[str | Override] = (),
            camera: Mapping[str, Any] | Camera | None = None,
            orbit: tuple[float, float] | None = None,
            camera_from_file: int | None = None, time: float | None = None,
            camera_source: str = "camera") -> Session:
        """Change what is rendered; every value is checked now (KurvError), and the session
        keeps its previous state when one is wrong.

        Args:
            size: (width, height) or "WxH".
            effect: the AO effect ("none", "curvature_ao", "ssao", "hbao", ...).
            radius: the frame's AO radius: "auto" or world units.
            view: the buffer the image shows ("composite", "ao", "depth", ...).
            ao_resolution: "full" or "half": the AO effect's resolution.
            params: effect name -> {parameter: value}, e.g. ``{"ssao": {"samples": 32}}``.
            overrides: ``"effect.param=value"`` texts, as ``--set`` takes them.
            camera: ``[camera]`` keys (eye, target, up, fov, near, far; or fit, direction,
                orbit, from_file), or a `Camera`; replaces the previous camera layer.
            orbit: (azimuth, elevation) in degrees around the fitted target.
            camera_from_file: look through the model file's camera of this index.
            time: pose an animated glTF model at this time of its clip, seconds (default: the
                scene's ``[animation]`` time, else the rest pose).
            camera_source: what errors of the camera layer name (the command line: --camera).
        """
        given = camera is not None or orbit is not None or camera_from_file is not None
        layer = self._layer.then(
            _layer(size=size, effect=effect, radius=radius, view=view,
                   ao_resolution=ao_resolution, params=params, overrides=overrides),
            (_camera_layer(camera, orbit, camera_from_file), camera_source) if given else None,
            _time(time))
        if self._scene is not None:
            self._stage = self._prepare(self._scene, layer)  # raises before anything changed
        self._layer = layer
        return self

    # -- state -------------------------------------------------------------------------------

    @property
    @guarded
    def scene(self) -> Any:
        """The scene as it is rendered: the file with the session's layers (a SceneFile)."""
        return self._layer.over(self._require())

    @property
    @guarded
    def stage(self) -> Any:
        """What the next frame renders (an engine/render/offscreen.py `Stage`): the model in
        its pose, the configuration and the camera."""
        self._require()
        return self._stage

    @property
    @guarded
    def config(self) -> FrameConfig:
        """The frame configuration the next frame renders with."""
        return self.stage.config

    @property
    @guarded
    def camera(self) -> Camera:
        """The camera of the next frame."""
        return self.stage.camera

    @property
    @guarded
    def radius(self) -> float:
        """The AO radius the next frame's effect runs with, world units."""
        stage = self.stage
        return ao_radius(stage.config, stage.model.rest_radius)

    # -- rendering ---------------------------------------------------------------------------

    @guarded
    def render(self, aov: str | None = None, **reference: Any) -> Image | np.ndarray:
        """The image (no `aov`), or buffer `aov` as a float32 array: depth, normal, albedo,
        curvature, ao_raw, ao (exported arrays, docs/architecture.md) or reference (the
        ray-traced ground truth; `reference` takes spp, reference_radius, workers, progress)."""
        if aov is None or aov == IMAGE:
            return self.shot().image
        return self.shot(aov, **reference).arrays[aov]

    @guarded
    def shot(self, *aovs: str, spp: int | None = None, reference_radius: float | None = None,
             workers: int | None = None, progress: bool = False,
             camera: Camera | None = None) -> Shot:
        """Render one frame: the image and the buffers `aovs` (see `render`), with what made
        them (effect, camera, radius). `reference_radius` is the reference's ray length (world
        units; default the effect's radius), `spp` its rays per pixel; `camera` renders this
        frame from another camera (the session's stays)."""
        stage = self.stage
        return self._shot(stage if camera is None else stage.with_camera(camera), aovs,
                          spp=spp, reference_radius=reference_radius, workers=workers,
                          progress=progress)

    def _shot(self, stage: Any, aovs: Sequence[str], *, spp: int | None = None,
              reference_radius: float | None = None, workers: int | None = None,
              progress: bool = False) -> Shot:
        """`shot` of `stage`."""
        from kurv.engine.reference import DEFAULT_SPP
        from kurv.engine.reference.reference_ao import ReferenceSettings

        known = [*pipeline().exports, REFERENCE]
        for name in aovs:
            if name not in known:
                raise KurvError(f"unknown buffer '{name}' (known: {', '.join(known)})")
        self._check_running([stage.config.settings.effect])
        settings = None
        if REFERENCE in aovs:  # checked before anything renders: its rays and memory too
            from kurv.engine.reference.budget import check_memory, check_rays
            from kurv.tools.reference import reference_radius as reference_ray_length

            with named_as({"radius": "reference_radius"}):
                settings = ReferenceSettings(reference_ray_length(stage, reference_radius),
                                             DEFAULT_SPP if spp is None else spp)
                settings.check()
            check_rays(stage.size, settings.spp, workers=workers)
            with self._size_named():
                check_memory(stage.size, source="size")
        result = self.offscreen.render(stage, [a for a in aovs if a != REFERENCE])
        if settings is not None:
            from kurv.tools.reference import trace_reference

            result.arrays[REFERENCE] = trace_reference(stage, settings, workers=workers,
                                                       progress=progress).ao
        effect = stage.config.settings.effect
        radius = ao_radius(stage.config, stage.model.rest_radius)
        return Shot(Image(result.image, effect, radius), result.arrays, stage.camera, effect,
                    radius, self._radius_from(stage))

    @guarded
    def previous_frame(self, fps: float = 24.0) -> None:
        """Render (and drop) the frame 1 / `fps` seconds before the current pose, from the
        same camera, so that the next shot's ``motion`` buffer holds an animated model's motion
        over one frame (a static scene's is 0: its camera did not move). The pose stays."""
        stage = self.stage
        self.offscreen.reset_history()
        clip, time = stage.pose
        if stage.model.animation is None or clip is None:  # the rest pose: no clip plays
            return
        speed = stage.scene.animation.speed if stage.scene.animation is not None else 1.0
        try:
            self.offscreen.render(stage.with_pose(clip, max(time - speed / fps, 0.0)))
        finally:
            stage.posed()

    @guarded
    def turntable(self, views: int) -> Frames:
        """`views` images around the model, one turn about the up axis (`turntable_shots`);
        a notebook shows them as an animated GIF."""
        return Frames([shot.image for shot in self.turntable_shots(views)],
                      TURNTABLE_SECONDS * 1000 / views)

    @guarded_iter
    def turntable_shots(self, views: int) -> Iterator[Shot]:
        """`views` frames around the model, each rendered when it is taken: the camera turns
        about its up axis through its target in equal steps, starting where it is, at one
        distance (a fitted camera's: the largest of every view's fit, so that no view crops
        the model); an explicit camera's near and far widen to keep the model in range."""
        from kurv.engine.scene.camera import turntable_cameras
        from kurv.engine.scene.scene_file import clip_range

        if isinstance(views, bool) or not isinstance(views, int) or views < 1:
            raise KurvError(f"{views!r} is not a number of views (1 or more)")
        stage = self.stage
        scene = stage.scene
        fitted = scene.camera is None and scene.file_camera is None
        w, h = stage.size
        cameras = turntable_cameras(stage.camera, views, stage.posed().sample_points()
                                    if fitted else None, w / h)
        if not fitted:
            bounds = stage.posed().bounds
            cameras = [dataclasses.replace(c, near=min(c.near, near), far=max(c.far, far))
                       for c in cameras for near, far in [clip_range(np.asarray(c.eye), bounds)]]
        for camera in cameras:
            yield self._shot(stage.with_camera(camera), ())

    @guarded
    def animation(self, frames: int, fps: float = 24.0) -> Frames:
        """`frames` images of an animated glTF model's clip (`animation_shots`); a notebook
        shows them as an animated GIF."""
        return Frames([shot.image for shot in self.animation_shots(frames, fps)], 1000 / fps)

    @guarded_iter
    def animation_shots(self, frames: int, fps: float = 24.0) -> Iterator[Shot]:
        """`frames` frames of the clip, each rendered when it is taken: frame i at time + speed
        x i / `fps` (the scene's ``[animation]`` clip, time and speed, or the session's time),
        all from one camera: a fitted camera frames every pose of the sequence (a single shot's
        frames its own pose), an explicit one stays. The model is posed as before afterwards."""
        if isinstance(frames, bool) or not isinstance(frames, int) or frames < 1:
            raise KurvError(f"{frames!r} is not a number of frames (1 or more)")
        if not (isinstance(fps, (int, float)) and np.isfinite(fps) and fps > 0):
            raise KurvError(f"{fps!r} is not a number of frames per second (more than 0)")
        stage = self.stage
        scene = stage.scene
        if stage.model.animation is None:
            raise KurvError("--frames needs an animated glTF model", scene.source)
        start = stage.pose[1]
        speed = scene.animation.speed if scene.animation is not None else 1.0
        times = [start + speed * i / fps for i in range(frames)]
        try:
            if scene.camera is None and scene.file_camera is None:  # fitted: the whole clip
                stage = stage.with_camera(_clip_camera(stage, times))
            for t in times:
                yield self._shot(stage.at(t), ())
        finally:
            self._stage.posed()

    # -- measuring ---------------------------------------------------------------------------

    @guarded
    def profile(self, effects: str | Sequence[str] | None = None, **options: Any) -> Profile:
        """Time each AO effect (or variant, e.g. ``"hbao[4x4]"``) as ``kurv profile`` does;
        `options`: frames, warmup, timer, baseline. The report is its JSON document."""
        from kurv.tools.profile_report import summarise

        run = self.profile_run(_variants(effects, "profile"), **options)
        return Profile(summarise(run), run)

    @guarded
    def profile_run(self, variants: list[Any], *, frames: int | None = None,
                    warmup: int | None = None, timer: str = "auto", baseline: str = "ssao",
                    progress: bool = False) -> Any:
        """`profile` for parsed variants (tools/variants.py): the ProfileRun."""
        from kurv.effects import NO_AO
        from kurv.tools.profile_run import (
            DEFAULT_FRAMES,
            DEFAULT_WARMUP,
            TIMER_MODES,
            check_frame_counts,
            profile_scene,
        )

        frames = DEFAULT_FRAMES if frames is None else frames
        warmup = DEFAULT_WARMUP if warmup is None else warmup
        check_frame_counts(frames, warmup)
        if timer not in TIMER_MODES:
            raise KurvError(f"'{timer}' is not one of {', '.join(TIMER_MODES)}", "timer")
        stage = self.stage
        self._check_running([NO_AO, *(v.effect for v in variants)], "profiled")
        try:
            return profile_scene(self.offscreen, stage.scene, variants,
                                 overrides=self._layer.params(), frames=frames,
                                 warmup=warmup, timer=timer, baseline=baseline,
                                 progress=progress)
        finally:
            stage.posed()  # the model as the session's frames show it

    @guarded
    def compare(self, effects: str | Sequence[str] | None = None, *,
                radius: float | None = None, **options: Any) -> Any:
        """Score AO effects against the ray-traced reference as ``kurv compare`` does; every
        effect runs at one radius (`radius`, world units; default the session's). `options`:
        spp, weighting, workers, cache, progress. A tools/comparison.py `Comparison`: `scores`,
        `images`, `to_json()`."""
        return self.compare_variants(_variants(effects, "compare"), radius=radius, **options)

    @guarded
    def compare_variants(self, variants: list[Any], *, radius: float | None = None,
                         **options: Any) -> Any:
        """`compare` for parsed variants (tools/variants.py)."""
        from kurv.tools.comparison import compare

        stage = self.stage
        self._check_running([v.effect for v in variants], "compared")
        options.setdefault("progress", False)
        try:
            with self._size_named():
                return compare(self.offscreen, stage.scene, variants, radius=radius,
                               overrides=self._layer.params(), **options)
        finally:
            stage.posed()

    @guarded
    def compare_motion(self, variants: list[Any], sequence: Any, *,
                       radius: float | None = None, **options: Any) -> Any:
        """Score parsed variants in motion (``kurv compare --motion``; tools/motion_compare.py):
        `sequence` a `MotionSequence`; `options`: spp, weighting, workers, cache, progress."""
        from kurv.tools.motion_compare import compare_motion

        stage = self.stage
        self._check_running([v.effect for v in variants], "compared")
        options.setdefault("progress", False)
        try:
            with self._size_named():
                return compare_motion(self.offscreen, stage.scene, variants, sequence,
                                      radius=radius, overrides=self._layer.params(),
                                      **options)
        finally:
            stage.posed()

    # -- inside ------------------------------------------------------------------------------

    def _radius_from(self, stage: Any) -> str:
        """Where the radius of `stage`'s frames comes from, in words."""
        config = stage.config
        effect = config.settings.effect
        if config.of(effect).radius is not None:
            return f"{effect}.radius"
        if config.settings.radius == "auto":
            return f"auto: {AUTO_RADIUS:g} x bounding radius {stage.model.rest_radius:.4g}"
        if self._layer.sets("radius"):
            return "the radius given"  # --radius, or the API's radius=
        return "the scene file's radius"

    def _require(self) -> Any:
        if self._closed:
            raise KurvError("this session is closed")
        if self._scene is None:
            raise KurvError("no scene is open: call open() first")
        return self._scene

    @contextlib.contextmanager
    def _size_named(self, scene: Any = None) -> Iterator[None]:
        """A size refused (a frame or a reference too large: FrameSizeError, or a ParamError
        of source ``size``) names ``size`` when the session set it, else the scene file."""
        from kurv.engine.render.limits import FrameSizeError

        try:
            yield
        except (FrameSizeError, ParamError) as err:
            if not isinstance(err, FrameSizeError) and err.source != "size":
                raise
            source = "size" if self._layer.sets("size") else (scene or self._scene).source
            raise ParamError(err.message, source) from None

    def _prepare(self, scene: Any, layer: SessionLayer) -> Any:
        """The stage of `scene` under `layer`, checked (it raises before anything changed), with
        its warnings and notes reported."""
        effective = layer.over(scene)
        with self._size_named(scene):
            stage = self.offscreen.stage(effective, overrides=layer.params(), time=layer.time)
        radius = ao_radius(stage.config, stage.model.rest_radius)
        warning = radius_warning(radius, stage.model.rest_radius)
        if warning:
            self.report(f"warning: {KurvError(warning, effective.source)}")  # escaped, cut
        for note in _inapplicable_notes(stage.config, layer.params()):
            self.report(note)
        return stage

    def _check_running(self, running: Sequence[str], verb: str = "") -> None:
        """A parameter set for an AO effect that does not run is an error naming the one that
        runs, unless the scene file has that effect's table (then a note: the value is kept
        with it). Other effects (blur, curvature, composite) are stages of every frame."""
        ao = set(ao_effect_names())
        tables = set(self._scene.tables) if self._scene is not None else set()
        what = (f"the effect is {running[0]}" if not verb else
                f"{verb}: {', '.join(dict.fromkeys(running))}")
        for source, o in self._layer.values:  # the settings' owner, "frame", is no AO effect
            if o.owner not in ao or o.owner in running:
                continue
            if o.owner in tables:
                self.report(f"note: {source}: {o.owner}.{o.name}: {o.owner} is not running "
                            f"({what}); the value stays with the scene's "
                            f"[params.{o.owner}]")
                continue
            hint = (f"make {o.owner} the effect" if not verb
                    else f"list {o.owner} among the effects")
            raise KurvError(f"{o.owner}.{o.name} is a parameter of {o.owner}, which is not "
                            f"running ({what}); {hint} to use it", source)


def _inapplicable_notes(config: FrameConfig, values: Sequence[Override]) -> list[str]:
    """One note per parameter set (--set, `set_params`) on the running effect that has no
    effect in `config` (engine/params.py `Applies`)."""
    from kurv.engine.params import spec

    effect = config.settings.effect
    params = config.of(effect)
    notes = []
    for name in dict.fromkeys(o.name for o in values if o.owner == effect):
        s = spec(params, name)
        if not s.applies_to(params):
            assert s.applies is not None
            why = s.applies.never or f"it applies only when {s.applies.describe()}"
            notes.append(f"note: {effect}.{name} has no effect here: {why}")
    return notes


def _clip_camera(stage: Any, times: list[float]) -> Any:
    """The fitted camera that frames `stage`'s model in every pose at `times` (up to
    `CLIP_FIT_POSES` of them, evenly spread), so that nothing of it leaves the picture."""
    picks = sorted({round(i * (len(times) - 1) / max(CLIP_FIT_POSES - 1, 1))
                    for i in range(min(len(times), CLIP_FIT_POSES))})
    points = [stage.at(times[i]).posed().sample_points(limit=CLIP_FIT_POINTS) for i in picks]
    w, h = stage.size
    return stage.scene.resolve_camera(stage.model, w / h, np.concatenate(points))


def _time(time: float | None) -> float | None:
    """The API's `time`, checked: seconds, 0 or more (None: not given)."""
    if time is not None and not (isinstance(time, (int, float)) and not isinstance(time, bool)
                                 and np.isfinite(time) and time >= 0):
        raise KurvError(f"{time!r} must be a time in seconds, 0 or more", "time")
    return None if time is None else float(time)


def open(scene: str | Path | None = None, **changes: Any) -> Session:  # noqa: A001
    """A `Session` showing `scene` (a scene file or model file; None: the bundled default
    scene), with `changes` applied as `Session.set` takes them. Use it in ``with``."""
    session = Session(report=changes.pop("report", None), ctx=changes.pop("ctx", None))
    try:
        session.set(**changes)
        session.open(scene)
    except BaseException:
        session.close()
        raise
    return session


def _layer(*, params: Mapping[str, Mapping[str, Any]] | None,
           overrides: Iterable[str | Override], **settings: Any
           ) -> tuple[tuple[str, Override], ...]:
    """One `Session.set` call's values, typed and checked against kurv's declarations (a
    KurvError naming the first wrong one): the settings given, ``--set`` texts (parsed here,
    the API's edge) or Overrides, then parameter values; each with where it came from."""
    defaults = default_config()
    effect = settings.pop("effect", None)
    given = [Override(SETTINGS, k, parse_size(v) if k == "size" and isinstance(v, str) else v)
             for k, v in settings.items() if v is not None]
    # "curvature_ao[high]": the effect, then its presets' values (engine/config.py)
    choice = defaults.effect_choice(effect) if effect is not None else []
    given += choice[:1]
    sets = [o if isinstance(o, Override) else parse_override(o, defaults) for o in overrides]
    values: list[Override] = []
    for owner, table in (params or {}).items():
        if not isinstance(table, Mapping):
            raise ParamError(f"params['{owner}'] must be a mapping of parameter values")
        values += Override.each(owner, table)
    checked = (defaults.with_layer(given).with_layer(choice[1:], source="effect")
               .with_layer(sets, source="--set").with_layer(values))
    return tuple((source, Override(o.owner, o.name, getattr(
        checked.settings if o.owner == SETTINGS else checked.of(o.owner), o.name)))
        for source, group in (("settings", given), (PRESET_SOURCE, choice[1:]),
                              ("--set", sets), ("params", values))
        for o in group)


def _camera_layer(camera: Mapping[str, Any] | Camera | None, orbit: Any,
                  camera_from_file: int | None) -> dict[str, Any]:
    """``[camera]`` keys from the API's camera arguments."""
    if isinstance(camera, Camera):
        layer: dict[str, Any] = to_dict(camera)
    elif camera is not None:
        if not isinstance(camera, Mapping):
            raise ParamError("camera must be a mapping of [camera] keys or a Camera", "camera")
        layer = dict(camera)
    else:
        layer = {}
    if orbit is not None:
        layer["orbit"] = list(orbit) if isinstance(orbit, (list, tuple)) else orbit
    if camera_from_file is not None:
        layer["from_file"] = camera_from_file
    return layer


def _variants(effects: str | Sequence[str] | None, command: str) -> list[Any]:
    """Parsed variants (tools/variants.py); by default the command's own list."""
    from kurv.tools.variants import COMPARE_EFFECTS, PROFILE_EFFECTS, variants_or_defaults

    defaults = PROFILE_EFFECTS if command == "profile" else COMPARE_EFFECTS
    text = effects if effects is None or isinstance(effects, str) else ",".join(effects)
    return variants_or_defaults(text, defaults, "effects")
