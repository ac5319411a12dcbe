"""Headless rendering of scene files into images and arrays (for the tools, the API, the tests).

Three parts, and no configuration held between calls:

- a `Stage` is what one frame draws, as a value: the scene file, its model, the pose, the
  checked `FrameConfig` and the camera. `OffscreenRenderer.stage()` prepares one from a scene
  file plus the command line's layers (``--set`` overrides, settings such as the effect, view
  or size), poses the model and fits the camera for the frame's aspect; a variant or another
  view is the same stage ``with_config``, ``with_camera`` or ``at`` another time, made without
  preparing anything again.
- a `HeadlessTarget` is the RGBA8 texture and framebuffer of one size the frame is drawn into;
  the renderer owns one and replaces it when the size changes.
- `OffscreenRenderer.render(stage, exports)` draws that stage (`Renderer.render(target, size,
  camera, config)`) and returns the image and any exported buffers as numpy arrays.

Between calls the renderer keeps only caches and GL resources (loaded models, keyed by path
and modification time; the uploaded model; the target; the effects' programs) and the history
that temporal passes carry through a sequence: consecutive frames of one model and one
configuration (a camera or a pose changed in between) are a sequence; a frame of another model
or configuration, or after a frame drawn through the `Renderer` by someone else (the profiler),
starts a new one, and `reset_history` cuts one. Every method makes the renderer's context
current first: callers never juggle contexts.
"""

from __future__ import annotations

import dataclasses
import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import moderngl
import numpy as np

from kurv.engine.config import SETTINGS, FrameConfig
from kurv.engine.errors import KurvError, ParamError
from kurv.engine.params import Override
from kurv.engine.render.context import RenderContext, create_headless_context
from kurv.engine.render.limits import FrameSizeError, check_frame_memory, check_frame_size
from kurv.engine.render.pipeline import Pipeline
from kurv.engine.render.renderer import Renderer
from kurv.engine.render.resources import release_framebuffer
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.loader import load_model
from kurv.engine.scene.model import Scene
from kurv.engine.scene.scene_file import SceneFile

MAX_ERROR_FLAGS = 16  # glGetError calls that clear every recorded error (GL has a handful)


@dataclass(frozen=True, eq=False)  # two stages are equal when they are one (a model is big)
class Stage:
    """What one frame draws: a scene file's model in a pose, seen by a camera, configured.

    Made by `OffscreenRenderer.stage`; the other methods return changed copies. The model is
    the loader's shared CPU object: `OffscreenRenderer.render` puts it in this stage's `pose`
    before it draws (`Scene.set_pose` is a no-op when the pose is already that one).

    Attributes:
        scene: the scene file the stage was prepared from (what errors name, its animation).
        model: the loaded model.
        config: the frame's configuration, checked against the driver's limits.
        camera: the view.
        pose: (clip, time in seconds) to draw the model in; (None, 0.0) is the rest pose.
    """

    scene: SceneFile
    model: Scene
    config: FrameConfig
    camera: Camera
    pose: tuple[int | str | None, float] = (None, 0.0)

    @property
    def size(self) -> tuple[int, int]:
        """The frame's size (width, height) in pixels."""
        w, h = self.config.settings.size
        return int(w), int(h)

    def with_config(self, config: FrameConfig) -> Stage:
        """This stage with another configuration (a variant: `OffscreenRenderer.check` it)."""
        return dataclasses.replace(self, config=config)

    def with_camera(self, camera: Camera) -> Stage:
        """This stage seen from `camera`."""
        return dataclasses.replace(self, camera=camera)

    def with_pose(self, clip: int | str | None, time: float) -> Stage:
        """This stage with the model in `clip` at `time` seconds."""
        return dataclasses.replace(self, pose=(clip, float(time)))

    def at(self, time: float | None) -> Stage:
        """This stage at clip time `time` (seconds) of the scene's ``[animation]`` (clip 0
        without one); None: the scene's own time, or the rest pose."""
        return dataclasses.replace(self, pose=self.scene.pose(self.model, time))

    def posed(self) -> Scene:
        """The model, put in this stage's pose (for what reads its vertices: a fit, a ray)."""
        self.model.set_pose(*self.pose)
        return self.model


@dataclass
class RenderResult:
    """One rendered frame."""

    image: np.ndarray  # (h, w, 3) uint8 sRGB, row 0 at the top
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    camera: Camera | None = None
    config: FrameConfig | None = None


class HeadlessTarget:
    """An RGBA8 colour texture of one size and its framebuffer: where a headless frame's image
    goes. Its owner releases it (`release`, idempotent)."""

    def __init__(self, ctx: moderngl.Context, size: tuple[int, int]):
        self.ctx = ctx
        self.size = (int(size[0]), int(size[1]))
        self.texture = ctx.texture(self.size, 4)
        self.framebuffer = ctx.framebuffer(color_attachments=[self.texture])
        self._released = False

    def read_image(self) -> np.ndarray:
        """The image drawn: (h, w, 3) uint8, row 0 at the top (GL's row 0 is the bottom)."""
        w, h = self.size
        raw = np.frombuffer(self.texture.read(), dtype=np.uint8).reshape(h, w, 4)
        return np.ascontiguousarray(raw[::-1, :, :3])

    def release(self) -> None:
        """Free the framebuffer and the texture."""
        if self._released:
            return
        release_framebuffer(self.ctx, self.framebuffer)  # it may be the bound one
        self.texture.release()
        self._released = True


class OffscreenRenderer:
    """Renders stages of scene files without a window.

    Args:
        pipeline: the effects and the frame recipe (`kurv.effects.pipeline()`).
        ctx: an existing moderngl context to draw in (the caller keeps owning it); by default
            the renderer creates a headless EGL context and releases it in `close`.
    """

    def __init__(self, pipeline: Pipeline, ctx: moderngl.Context | None = None):
        self.owns_context = ctx is None
        self.ctx = ctx or create_headless_context()
        self.pipeline = pipeline
        self.activate()
        self.rc = RenderContext(self.ctx)
        self.renderer = Renderer(self.rc, pipeline)
        self._models: dict[tuple[str, float], Scene] = {}
        self._target: HeadlessTarget | None = None
        # The sequence the last frame belonged to: its model, its configuration and the graph
        # the Renderer ran for it (another graph there: someone else drew a frame since).
        self._sequence: tuple[Scene, FrameConfig, Any] | None = None
        self._closed = False

    # -- ownership ---------------------------------------------------------------------------

    def __enter__(self) -> OffscreenRenderer:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def activate(self) -> None:
        """Make this renderer's context the current one (every method does this first)."""
        self.ctx.__enter__()

    def close(self) -> None:
        """Free every GL object this renderer made, and its context if it created it."""
        if self._closed:
            return
        self.activate()
        self._release_target()
        self.renderer.release()
        self.rc.release()
        self._sequence = None
        if self.owns_context:
            # Released while current, the EGL context stayed bound in this thread, and a GLX
            # window opened later in the process failed in glXMakeCurrent (BadAccess).
            self.ctx.__exit__(None, None, None)
            self.ctx.release()
        self._closed = True

    def recover(self) -> None:
        """Put the context back in order after a GL error: the output target and every pooled
        texture are freed (a failed allocation may have left one half made), the default
        framebuffer is bound and the error flags are read until clear. The uploaded model and
        the caches stay, so the next frame renders as if nothing happened."""
        if self._closed:
            return
        self.activate()
        self._release_target()
        self.renderer.pool.clear()
        self.ctx.detect_framebuffer(0).use()
        for _ in range(MAX_ERROR_FLAGS):  # GL keeps one flag per kind of error
            if self.ctx.error == "GL_NO_ERROR":
                break

    # -- the stage ---------------------------------------------------------------------------

    def load_model(self, path: Path) -> Scene:
        """The model at `path`, loaded once per process (keyed by path and mtime)."""
        try:
            key = (str(Path(path).resolve()), os.path.getmtime(path))
        except OSError as err:
            raise KurvError(f"cannot read the model ({err.strerror or err})", path) from None
        if key not in self._models:
            self._models[key] = load_model(path)
        return self._models[key]

    def stage(self, scene: SceneFile, *, config: FrameConfig | None = None,
              overrides: Iterable[Override] = (), camera: Camera | None = None,
              time: float | None = None, **settings: Any) -> Stage:
        """Prepare frames of `scene`: its configuration, its model posed, the camera.

        Layers, each checked: `config` (default: the scene file's), then `overrides`
        (``--set``), then `settings` (frame-level values such as ``effect="ssao"``; None
        means "not given"). An animated model is posed at the scene's ``[animation]`` (or
        clip 0 at `time` seconds) before the camera is fitted for the frame's aspect. The model
        is uploaded now, so that a model the driver refuses fails here, not in a later frame.
        Raises SceneError or ParamError for bad input.
        """
        base = config if config is not None else scene.config
        given = {k: v for k, v in settings.items() if v is not None}
        config = base.with_layer(overrides, source="--set").with_layer(
            Override.each(SETTINGS, given))
        model = self.load_model(scene.model)
        pose = scene.pose(model, time)
        model.set_pose(*pose)
        w, h = config.settings.size
        camera = camera or scene.resolve_camera(model, w / h)
        self.check(config, camera, scene.source)
        self._upload(model)
        return Stage(scene, model, config, camera, pose)

    def check(self, config: FrameConfig, camera: Camera, source: Any = None) -> FrameConfig:
        """`config`, once a frame of it from `camera` is known to fit the driver's limits and
        the memory (before anything of its size is allocated); FrameSizeError (a SceneError)
        naming `source`."""
        self.activate()
        size = tuple(config.settings.size)
        try:
            check_frame_size(self.ctx, size)
            check_frame_memory(self.renderer.declare(None, size, camera, config))
        except ParamError as err:
            raise FrameSizeError(err.message, source) from None
        return config

    # -- frames ------------------------------------------------------------------------------

    def reset_history(self) -> None:
        """A camera cut: the next frame starts a new history (frame index 0, no motion)."""
        self.renderer.reset_history()

    def render(self, stage: Stage, exports: Iterable[str] = ()) -> RenderResult:
        """Render one frame of `stage`; `exports` are buffer names to return as arrays.

        The frame continues the sequence of the previous one (its temporal history, its
        motion) when it has the same model and configuration; otherwise the history starts
        again, as after `reset_history`.
        """
        self.activate()
        exports = tuple(dict.fromkeys(exports))
        self._upload(stage.model)
        graph = self.renderer.last_graph
        if self._sequence is not None and not (
                self._sequence[0] is stage.model and self._sequence[2] is graph
                and self._sequence[1] == stage.config):
            self.renderer.reset_history()  # other settings: nothing accumulated applies
        stage.posed()
        size = stage.size
        target = self._target_for(size)
        textures = self.renderer.render(target.framebuffer, size, stage.camera, stage.config,
                                        exports)
        self._sequence = (stage.model, stage.config, self.renderer.last_graph)
        arrays = {name: self.renderer.read(name, textures) for name in exports}
        return RenderResult(target.read_image(), arrays, stage.camera, stage.config)

    def _upload(self, model: Scene) -> None:
        """Make `model` the uploaded scene (a new one starts a new history)."""
        uploaded = self.renderer.scene
        if uploaded is None or uploaded.model is not model:
            self.activate()
            self.renderer.set_scene(model)
            self._sequence = None

    def _target_for(self, size: tuple[int, int]) -> HeadlessTarget:
        if self._target is None or self._target.size != size:
            self._release_target()  # one size at a time is the common case
            self._target = HeadlessTarget(self.ctx, size)
        return self._target

    def _release_target(self) -> None:
        if self._target is not None:
            self._target.release()
            self._target = None
