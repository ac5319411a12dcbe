"""The frame renderer: owns the effects, declares each frame, runs it and reads buffers back.

Used the same way by the headless tools (engine/offscreen.py) and the demo window: set a scene,
set the frame settings and effect parameters, then `render(target, size, camera)` once per frame.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from pyglm import glm

from kurv.effects import registry
from kurv.effects.composite import VIEWS
from kurv.engine.render.context import RenderContext
from kurv.engine.render.frame import NO_EFFECT, Frame, FrameSettings
from kurv.engine.render.graph import NullProfiler, RenderGraph
from kurv.engine.render.resources import GLAllocator, TexturePool
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.model import GpuScene, Scene

# Exported arrays keep these many channels (DESIGN.md: normal and albedo are RGB).
EXPORT_CHANNELS = {"normal": 3, "albedo": 3}
_DTYPES = {"f1": np.uint8, "f2": np.float16, "f4": np.float32}


class Renderer:
    """Renders frames of one scene with the selected AO effect and view.

    Args:
        rc: the RenderContext to draw with.
    """

    def __init__(self, rc: RenderContext):
        self.rc = rc
        self.effects = {name: cls(rc) for name, cls in registry().items()}
        self.pool = TexturePool(GLAllocator(rc.ctx))
        self.profiler: Any = NullProfiler()
        self.settings = FrameSettings()
        self.scene: GpuScene | None = None
        self.last_graph: RenderGraph | None = None
        # Called after composite with the Frame; each adds passes drawing over "screen" (the
        # demo's UI), declared and timed like every other pass.
        self.overlays: list[Callable[[Frame], None]] = []

    # -- configuration ---------------------------------------------------------------------

    def set_scene(self, scene: Scene) -> None:
        """Upload `scene`, replacing the current one."""
        if self.scene is not None:
            self.scene.release()
        self.scene = GpuScene(self.rc.ctx, scene, self.rc.white_texture)

    def set_settings(self, effect: str | None = None, view: str | None = None) -> None:
        """Select the AO effect (or "none") and the view; raises KeyError for unknown names."""
        if effect is not None:
            if effect != NO_EFFECT and not getattr(self.effects.get(effect), "is_ao", False):
                raise KeyError(f"unknown AO effect '{effect}'")
            self.settings.effect = effect
        if view is not None:
            if view not in VIEWS:
                raise KeyError(f"unknown view '{view}'")
            self.settings.view = view

    # -- frames ----------------------------------------------------------------------------

    def build_graph(self, target: Any, size: tuple[int, int], camera: Camera,
                    exports: tuple[str, ...] = ()) -> RenderGraph:
        """Declare the frame: G-buffer, what the view and exports need, composite, overlays."""
        graph = RenderGraph(size)
        graph.import_target("screen", target, size)
        frame = Frame(graph, self.rc, self.effects, camera, self.scene, self.settings)
        frame.build("composite")
        for overlay in self.overlays:
            overlay(frame)
        for name in exports:
            resolved = frame.resource(name)
            if resolved is not None:
                graph.export(resolved)
        return graph

    def render(self, target: Any, size: tuple[int, int], camera: Camera,
               exports: tuple[str, ...] = ()) -> dict[str, Any]:
        """Render one frame into framebuffer `target` of pixel `size`.

        Args:
            target: the framebuffer to draw the final image into.
            size: (width, height) in pixels.
            camera: the view.
            exports: resource names to keep readable (see `read`).

        Returns:
            The exported textures by resource name (valid until the next frame).
        """
        graph = self.build_graph(target, size, camera, exports)
        view = camera.view_matrix()
        proj = camera.projection(size[0] / size[1])
        radius, depth_range = self._scene_extent(view, camera)
        self.rc.set_frame(view, proj, size, camera.fov, camera.near, camera.far, radius,
                          depth_range)
        self.profiler.begin_frame()
        textures = graph.execute(self.rc.ctx, self.pool, self.profiler, {"camera": camera})
        self.profiler.end_frame()
        self.pool.end_frame()
        self.last_graph = graph
        return {name: textures[graph.resolve(name)] for name in exports
                if graph.has(name) and graph.resolve(name) in textures}

    def _scene_extent(self, view: glm.mat4, camera: Camera) -> tuple[float, tuple[float, float]]:
        if self.scene is None:
            return 1.0, (camera.near, camera.far)
        s = self.scene.scene
        centre = view * glm.vec4(*s.centre, 1.0)
        d = -centre.z
        return s.radius, (max(d - s.radius, camera.near), max(d + s.radius, camera.near * 2))

    def read(self, name: str, textures: dict[str, Any], size: tuple[int, int]) -> np.ndarray:
        """A rendered buffer as a float32 array, DESIGN.md conventions (row 0 at the top).

        ``ao`` and ``ao_raw`` are zeros when no AO effect runs (A = 0).
        """
        if name not in textures:
            if name in ("ao", "ao_raw") and self.settings.effect == NO_EFFECT:
                return np.zeros((size[1], size[0]), dtype=np.float32)
            raise KeyError(f"'{name}' was not exported in this frame")
        return texture_to_array(textures[name], EXPORT_CHANNELS.get(name))


def texture_to_array(texture: Any, channels: int | None = None) -> np.ndarray:
    """Read a texture as float32 (h, w) or (h, w, c), row 0 at the top of the image."""
    w, h = texture.size
    dtype = _DTYPES[texture.dtype]
    data = np.frombuffer(texture.read(), dtype=dtype).reshape(h, w, texture.components)
    data = data[::-1].astype(np.float32)
    if texture.dtype == "f1":
        data /= 255.0
    if channels is not None:
        data = data[..., :channels]
    if data.shape[-1] == 1:
        data = data[..., 0]
    return np.ascontiguousarray(data)
