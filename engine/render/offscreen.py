"""Headless rendering of scene files into images and arrays (for the tools, the API, the tests).

An `OffscreenRenderer` owns one GL context (its own EGL context unless one is handed in), the
`Renderer` on it and everything they create; ``with OffscreenRenderer(pipeline) as r:`` frees it
all on exit. `configure()` takes a scene file plus the command line's layers (``--set``
overrides, settings such as the effect, view or size) into one checked `FrameConfig`;
`render()` returns the image and any exported buffers as numpy arrays; consecutive frames of
one configuration (a camera or a pose changed in between) are a sequence, whose history temporal
passes carry on (`reset_history` cuts it). Loaded models are cached
by path and modification time, so rendering several scene files of one model loads it once.
Every method makes the renderer's context current first: callers never juggle contexts.
"""

from __future__ import annotations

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


@dataclass
class RenderResult:
    """One rendered frame."""

    image: np.ndarray  # (h, w, 3) uint8 sRGB, row 0 at the top
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    camera: Camera | None = None
    config: FrameConfig | None = None


class OffscreenRenderer:
    """Renders scene files without a window.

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
        self.config = FrameConfig.defaults(pipeline)
        self.camera: Camera | None = None
        self.model: Scene | None = None
        self._models: dict[tuple[str, float], Scene] = {}
        self._target: tuple[Any, Any] | None = None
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
        if self.owns_context:
            # Released while current, the EGL context stayed bound in this thread, and a GLX
            # window opened later in the process failed in glXMakeCurrent (BadAccess).
            self.ctx.__exit__(None, None, None)
            self.ctx.release()
        self._closed = True

    def recover(self) -> None:
        """Put the context back in order after a GL error: the output target and every pooled
        texture are freed (a failed allocation may have left one half made), the default
        framebuffer is bound and the error flags are read until clear. The scene, the
        configuration and the camera stay, so the next frame renders as if nothing happened."""
        if self._closed:
            return
        self.activate()
        self._release_target()
        self.renderer.pool.clear()
        self.ctx.detect_framebuffer(0).use()
        for _ in range(MAX_ERROR_FLAGS):  # GL keeps one flag per kind of error
            if self.ctx.error == "GL_NO_ERROR":
                break

    # -- configuration -----------------------------------------------------------------------

    @property
    def size(self) -> tuple[int, int]:
        """The configured image size (width, height) in pixels."""
        return tuple(self.config.settings.size)

    def load_model(self, path: Path) -> Scene:
        """The model at `path`, loaded once per process (keyed by path and mtime)."""
        try:
            key = (str(Path(path).resolve()), os.path.getmtime(path))
        except OSError as err:
            raise KurvError(f"cannot read the model ({err.strerror or err})", path) from None
        if key not in self._models:
            self._models[key] = load_model(path)
        return self._models[key]

    def configure(self, scene: SceneFile, *, config: FrameConfig | None = None,
                  overrides: Iterable[Override] = (), camera: Camera | None = None,
                  time: float | None = None, **settings: Any) -> FrameConfig:
        """Prepare the next frames: scene, configuration, pose and camera.

        Layers, each checked: `config` (default: the scene file's), then `overrides`
        (``--set``), then `settings` (frame-level values such as ``effect="ssao"``; None
        means "not given"). An animated model is posed at the scene's ``[animation]`` (or
        clip 0 at `time` seconds) before the camera is fitted. Raises SceneError or ParamError
        for bad input; the renderer keeps its previous state then.
        """
        base = config if config is not None else scene.config
        given = {k: v for k, v in settings.items() if v is not None}
        config = base.with_layer(overrides, source="--set").with_layer(
            Override.each(SETTINGS, given))
        model = self.load_model(scene.model)
        model.set_pose(*scene.pose(model, time))
        w, h = config.settings.size
        camera = camera or scene.resolve_camera(model, w / h)
        self.check(config, camera, scene.source)
        if model is not self.model:
            self.renderer.set_scene(model)  # a new scene starts a new history
            self.model = model
        elif config != self.config:
            self.renderer.reset_history()  # other settings: nothing accumulated applies
        self.config, self.camera = config, camera
        return config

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

    def set_time(self, scene: SceneFile, time: float) -> None:
        """Re-pose the configured model at clip time `time` (seconds); camera and settings
        stay (a frame of a sequence)."""
        if self.model is not None:
            self.model.set_pose(*scene.pose(self.model, time))

    def render(self, exports: Iterable[str] = (), *, config: FrameConfig | None = None,
               camera: Camera | None = None) -> RenderResult:
        """Render one frame of the configured model; `exports` are buffer names to return as
        arrays. `config` and `camera` (default: the configured ones) are this frame's values:
        a variant's configuration (`check`ed first) renders without reconfiguring."""
        camera = camera or self.camera
        config = config or self.config
        if camera is None:
            raise KurvError("nothing to render: configure() a scene first")
        self.activate()
        exports = tuple(dict.fromkeys(exports))
        size = tuple(config.settings.size)
        texture, fbo = self._target_for(size)
        textures = self.renderer.render(fbo, size, camera, config, exports)
        arrays = {name: self.renderer.read(name, textures) for name in exports}
        w, h = size
        raw = np.frombuffer(texture.read(), dtype=np.uint8).reshape(h, w, 4)
        return RenderResult(np.ascontiguousarray(raw[::-1, :, :3]), arrays, camera, config)

    def _target_for(self, size: tuple[int, int]) -> tuple[Any, Any]:
        if self._target is None or self._target[0].size != size:
            self._release_target()  # one size at a time is the common case
            texture = self.ctx.texture(size, 4)
            self._target = (texture, self.ctx.framebuffer(color_attachments=[texture]))
        return self._target

    def _release_target(self) -> None:
        if self._target is not None:
            texture, fbo = self._target
            release_framebuffer(self.ctx, fbo)
            texture.release()
            self._target = None
