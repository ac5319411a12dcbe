"""Headless rendering of scene files into images and arrays (for the tools and the tests).

`OffscreenRenderer` holds one standalone context and one `Renderer`; `configure()` applies a
scene file plus command-line overrides (size, effect, view, ``--set``), `render()` returns the
image and any exported buffers as numpy arrays. Loaded models are cached by path, so rendering
several scene files of one model loads it once.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import moderngl
import numpy as np

from kurv.engine.params import Override, apply_overrides
from kurv.engine.render.context import RenderContext, create_headless_context
from kurv.engine.render.renderer import Renderer
from kurv.engine.render.resources import release_framebuffer
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.gltf import load_model
from kurv.engine.scene.model import Scene
from kurv.engine.scene.scene_file import SceneFile, check_effect, check_view


@dataclass
class RenderResult:
    """One rendered frame."""

    image: np.ndarray  # (h, w, 3) uint8 sRGB, row 0 at the top
    arrays: dict[str, np.ndarray] = field(default_factory=dict)
    camera: Camera | None = None


class OffscreenRenderer:
    """Renders scene files without a window.

    Args:
        ctx: an existing moderngl context; by default a headless EGL context is created.
    """

    def __init__(self, ctx: moderngl.Context | None = None):
        self.ctx = ctx or create_headless_context()
        self.rc = RenderContext(self.ctx)
        self.renderer = Renderer(self.rc)
        self._models: dict[tuple[str, float], Scene] = {}
        self._targets: dict[tuple[int, int], tuple[Any, Any]] = {}
        self._scene: Scene | None = None
        self.camera: Camera | None = None
        self.size: tuple[int, int] = (0, 0)

    def load_model(self, path: Path) -> Scene:
        """The model at `path`, loaded once per process (keyed by path and mtime)."""
        key = (str(Path(path).resolve()), os.path.getmtime(path))
        if key not in self._models:
            self._models[key] = load_model(path)
        return self._models[key]

    def configure(
        self,
        scene: SceneFile,
        *,
        size: tuple[int, int] | None = None,
        effect: str | None = None,
        view: str | None = None,
        overrides: Iterable[Override] = (),
        camera: Camera | None = None,
    ) -> None:
        """Prepare the next frames: scene, size, effect, view, parameters and camera.

        Command-line values (`size`, `effect`, `view`, `overrides`) win over the scene file's.
        Raises SceneError or ParamError for bad input.
        """
        model = self.load_model(scene.model)
        if model is not self._scene:
            self.renderer.set_scene(model)
            self._scene = model
        self.size = size or scene.size
        self.renderer.set_settings(effect=check_effect(effect or scene.effect),
                                   view=check_view(view or scene.view))
        effects = self.renderer.effects
        params = apply_overrides({name: scene.params_for(name) for name in effects},
                                 list(overrides))
        for name, effect in effects.items():
            effect.params = params[name]
        self.camera = camera or scene.resolve_camera(model, self.size[0] / self.size[1])

    def render(self, exports: Iterable[str] = ()) -> RenderResult:
        """Render one frame as configured; `exports` are buffer names to return as arrays."""
        exports = tuple(dict.fromkeys(exports))
        texture, fbo = self._target(self.size)
        textures = self.renderer.render(fbo, self.size, self.camera, exports)
        arrays = {name: self.renderer.read(name, textures, self.size) for name in exports}
        raw = np.frombuffer(texture.read(), dtype=np.uint8).reshape(self.size[1], self.size[0], 4)
        return RenderResult(np.ascontiguousarray(raw[::-1, :, :3]), arrays, self.camera)

    def _target(self, size: tuple[int, int]):
        if size not in self._targets:
            for tex, fbo in self._targets.values():  # one size at a time is the common case
                release_framebuffer(self.ctx, fbo)
                tex.release()
            self._targets.clear()
            tex = self.ctx.texture(size, 4)
            self._targets[size] = (tex, self.ctx.framebuffer(color_attachments=[tex]))
        return self._targets[size]
