"""The frame renderer: owns one instance of each effect, declares each frame, runs and reads it.

Used the same way by the headless tools (engine/render/offscreen.py) and the demo window: set a
scene, then `render(target, size, camera, config)` once per frame with that frame's
configuration. The frame's passes come from the pipeline's recipe; the renderer adds the
imported target ``screen``, exports what the caller wants to read, and runs the graph with the
texture pool, the history store and the profiler.

Between frames the renderer keeps what temporal passes need: the history resources
(engine/render/history.py), the frame index (frames since the history began) and the previous
frame's camera (its view-projection), both in the frame's uniform block. `reset_history` starts
them again (a camera cut); a new scene and a resize do too (the latter through the store).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any, cast

import numpy as np
from pyglm import glm

from kurv.engine.config import FrameConfig
from kurv.engine.render.context import RenderContext
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.gpu_scene import GpuScene
from kurv.engine.render.graph import GraphError, NullProfiler, RenderGraph
from kurv.engine.render.history import HistoryStore
from kurv.engine.render.pipeline import Pipeline
from kurv.engine.render.resources import GLAllocator, TexturePool
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.model import Scene

# The channels an exported array keeps: normal and albedo are RGB (their w/alpha is internal);
# the depth is the last channel of its texture (R32F, or the w of an RGBA32F normal); motion is
# (dx, dy) pixels and the previous linear depth (its w is unused); an AO buffer from the
# temporal accumulation holds (A, frames accumulated, depth): A is the export.
EXPORT_CHANNELS = {"normal": slice(0, 3), "albedo": slice(0, 3), "depth": slice(-1, None),
                   "motion": slice(0, 3), "ao": slice(0, 1), "ao_raw": slice(0, 1)}
_DTYPES = {"f1": np.uint8, "f2": np.float16, "f4": np.float32}
TARGET = "screen"  # the imported output target every recipe draws its final image into


class Renderer:
    """Renders frames of one scene through a pipeline.

    Args:
        rc: the RenderContext to draw with.
        pipeline: the effects and the recipe (`kurv.effects.pipeline()` for kurv's frame).
    """

    def __init__(self, rc: RenderContext, pipeline: Pipeline):
        self.rc = rc
        self.pipeline = pipeline
        self.effects = {name: cls(rc) for name, cls in pipeline.effects.items()}
        self.pool = TexturePool(GLAllocator(rc.ctx))
        self.history = HistoryStore(self.pool)
        self.frame_index = 0  # frames rendered since the history began
        self._prev_view_proj: glm.mat4 | None = None  # the last frame's camera
        self._prev_size: tuple[int, int] | None = None
        self.profiler: Any = NullProfiler()
        self.scene: GpuScene | None = None
        self.last_graph: RenderGraph | None = None
        # Called last in every frame (Frame.add_overlays); each adds passes drawing over
        # "screen" (the demo's UI), declared and timed like every other pass.
        self.overlays: list[Callable[[Frame], None]] = []

    def set_scene(self, scene: Scene | None) -> None:
        """Upload `scene` (None: draw nothing), replacing and freeing the current one.

        The new scene is uploaded first: when that fails (a texture the driver refuses), the
        current one stays.
        """
        uploaded = None if scene is None else GpuScene(self.rc.ctx, scene, self.rc.white_texture)
        if self.scene is not None:
            self.scene.release()
        self.scene = uploaded
        self.reset_history()  # nothing of the old scene's frames applies to the new one

    def reset_history(self) -> None:
        """Start the history again (a camera cut): the next frame is frame 0, its previous
        camera is its own and no history resource holds a valid previous frame."""
        self.history.reset()
        self.frame_index = 0
        self._prev_view_proj = None

    def declare(self, target: Any, size: tuple[int, int], camera: Camera, config: FrameConfig,
                exports: Sequence[str] = ()) -> RenderGraph:
        """The graph of one frame: the recipe's passes, with `exports` kept readable."""
        graph = RenderGraph(size)
        graph.import_target(TARGET, target, size)
        frame = Frame(graph, self.rc, self.effects, config, camera, self.scene, exports,
                      self.overlays, self.frame_index)
        buffers = self.pipeline.declare(frame)
        for name in exports:
            if name not in buffers:
                raise GraphError(f"the frame made no buffer '{name}' (it made: "
                                 f"{', '.join(buffers)})")
            graph.export(buffers[name])
        graph.buffers = dict(buffers)  # export name -> resource, for reading back
        return graph

    def render(self, target: Any, size: tuple[int, int], camera: Camera, config: FrameConfig,
               exports: Sequence[str] = ()) -> dict[str, Any]:
        """Render one frame into framebuffer `target` of pixel `size`.

        Args:
            target: the framebuffer to draw the final image into.
            size: (width, height) in pixels.
            camera: the view.
            config: this frame's settings and effect parameters.
            exports: buffer names to keep readable (see `read`).

        Returns:
            The exported textures by buffer name (valid until the next frame).
        """
        graph = self.declare(target, size, camera, config, exports)
        view = camera.view_matrix()
        proj = camera.projection(size[0] / size[1])
        radius, depth_range = self.scene_extent(camera)
        pixels = (int(size[0]), int(size[1]))
        if self._prev_size is not None and pixels != self._prev_size:
            self.reset_history()  # a resize: last frame's pixels are not this frame's
        self._prev_size = pixels
        if self.scene is not None:
            self.scene.begin_frame()  # the pose drawn last frame becomes the previous pose
            if self.frame_index == 0:
                self.scene.reset_motion()  # no previous frame: nothing moved
        self.rc.set_frame_uniforms(view, proj, size, camera.fov, camera.near, camera.far,
                                   radius, depth_range, self._prev_view_proj, self.frame_index)
        self.profiler.begin_frame()
        textures = graph.execute(self.rc.ctx, self.pool, self.profiler, self.history)
        self.profiler.end_frame()
        self.pool.end_frame()
        self.history.end_frame()
        self._prev_view_proj = cast(glm.mat4, proj * view)  # pyglm's stub: a union
        self.frame_index += 1
        self.last_graph = graph
        return {name: textures[graph.buffers[name]] for name in exports}

    def scene_extent(self, camera: Camera) -> tuple[float, tuple[float, float]]:
        """The scene's bounding radius (world units) and the linear depths of the nearest and
        farthest points of its bounding sphere seen from `camera` (the frame's
        ``u_clip.w`` and ``u_depth_range``, which scale the depth and curvature views)."""
        view = camera.view_matrix()
        if self.scene is None:
            return 1.0, (camera.near, camera.far)
        s = self.scene.model
        x, y, z = (float(c) for c in s.centre)
        centre = cast(glm.vec4, view * glm.vec4(x, y, z, 1.0))  # pyglm's stub: a union
        d = -centre.z
        return s.radius, (max(d - s.radius, camera.near), max(d + s.radius, camera.near * 2))

    @staticmethod
    def read(name: str, textures: dict[str, Any]) -> np.ndarray:
        """An exported buffer as a float32 array (row 0 at the top of the image)."""
        if name not in textures:
            raise KeyError(f"'{name}' was not exported in this frame")
        array = texture_to_array(textures[name])
        channels = EXPORT_CHANNELS.get(name)
        if channels is not None and array.ndim == 3:
            array = array[..., channels]
            if array.shape[-1] == 1:
                array = array[..., 0]
        return np.ascontiguousarray(array)

    def release(self) -> None:
        """Free the effects' GL objects, the texture pool and the scene. Idempotent."""
        for effect in self.effects.values():
            effect.release()
        self.history.clear()
        self.pool.clear()
        self.set_scene(None)
        self.last_graph = None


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
