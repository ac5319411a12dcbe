"""Scenes ready to draw: world-space vertex batches on the CPU (engine/render/gpu_scene.py
uploads them).

A model's node hierarchy is flattened at load time (engine/scene/loader.py): every instance of a
mesh is transformed to world space and all primitives that share a base-colour texture, sampler,
alpha mode and sidedness are merged into one `Batch`, so a model with hundreds of nodes draws in
a handful of calls. An animated glTF scene keeps its `animation`: `Scene.set_pose` recomputes
the batches' positions and normals on the CPU for a time (skinning, morph targets, node
animation), and the renderer's `GpuScene` rewrites its vertex buffers when it sees the scene's
`version` change, so every pass and the ray-traced reference see the same deformed surface.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from PIL import Image

# Interleaved vertex layout: position (3), normal (3), uv (2), linear RGBA base colour (4).
VERTEX_FORMAT = "3f 3f 2f 4f"
VERTEX_ATTRIBUTES = ("in_position", "in_normal", "in_uv", "in_color")
FLOATS_PER_VERTEX = 12
# A batch with a normal texture adds the tangent (xyz, bitangent sign) and the normal map's uv.
NORMAL_MAPPED_FORMAT = VERTEX_FORMAT + " 4f 2f"
NORMAL_MAPPED_ATTRIBUTES = (*VERTEX_ATTRIBUTES, "in_tangent", "in_uv1")
FLOATS_PER_NORMAL_MAPPED_VERTEX = 18


@dataclass
class Batch:
    """Triangles drawn in one call: world-space vertices sharing one base-colour texture,
    sampler, alpha cutoff and sidedness."""

    vertices: np.ndarray  # (n, 12) float32, VERTEX_FORMAT; (n, 18) with a normal texture
    indices: np.ndarray  # (m, 3) uint32
    texture: Image.Image | None = None
    sampler: Any = None  # gltf_materials.Sampler: GL filter and wrap enums (None: defaults)
    alpha_cutoff: float | None = None  # alpha MASK: fragments below it are discarded
    double_sided: bool = True  # False: back faces are culled (glTF doubleSided false)
    blend: bool = False  # alpha BLEND: not in the G-buffer, drawn sorted by effects/transparent
    normal_texture: Image.Image | None = None  # tangent-space normals (linear RGB)
    normal_sampler: Any = None
    normal_scale: float = 1.0
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)  # linear RGB emissive factor
    emissive_texture: Image.Image | None = None  # sRGB
    emissive_sampler: Any = None
    occlusion_texture: Image.Image | None = None  # glTF's baked AO, R channel, linear
    occlusion_sampler: Any = None
    occlusion_strength: float = 0.0  # 0 without an occlusion texture
    surface_uv: tuple[int, int] = (0, 0)  # uv column of the emissive and occlusion maps
    # (k, 4, 4) float32 world matrices of an instanced batch, whose vertices are then in its
    # mesh's own space: the vertex shader places each of the k copies (None: world space)
    instances: np.ndarray | None = None

    @property
    def instance_count(self) -> int:
        """Copies drawn (1 unless the batch is instanced)."""
        return 1 if self.instances is None else len(self.instances)

    @property
    def triangle_count(self) -> int:
        """Number of triangles drawn, every instance counted."""
        return len(self.indices) * self.instance_count

    def world_positions(self, instance: int = 0) -> np.ndarray:
        """(n, 3) float32 world-space positions of one instance's vertices: the position
        column itself for a batch in world space, else the instance's matrix applied in
        float32, as the vertex shader applies it."""
        if self.instances is None:
            return self.vertices[:, :3]
        m = self.instances[instance]
        return self.vertices[:, :3] @ m[:3, :3].T + m[:3, 3]


@dataclass
class Scene:
    """A loaded model: draw batches plus what the camera and the UI need to know."""

    source: Path
    batches: list[Batch]
    bounds: np.ndarray  # (2, 3) min and max corner, world units
    node_count: int = 0
    mesh_count: int = 0
    info: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)  # what the loader ignored or skipped
    animation: Any = None  # gltf_batches.GltfAnimation of an animated glTF scene, else None
    gltf: Any = None  # the gltf_model.GltfModel it came from (cameras, clips), else None
    pose_clip: int | str | None = None  # the pose the batches hold
    pose_time: float = 0.0
    version: int = 0  # bumped whenever the batches' vertices change
    rest_bounds: np.ndarray | None = None  # the bounds as loaded, once a pose changed them

    def set_pose(self, clip: int | str | None, time: float) -> None:
        """Re-pose an animated scene: `clip` (name or index) at `time` seconds.

        Positions, normals and bounds are recomputed; the triangles and their order stay.
        A scene without animation ignores the call.
        """
        if self.animation is None or (clip, time) == (self.pose_clip, self.pose_time):
            return
        with np.errstate(all="ignore"):  # the reader refuses non-finite poses itself
            rows = self.animation.vertices(clip, time, [b.vertices for b in self.batches])
        for batch, new in zip(self.batches, rows, strict=True):
            batch.vertices = new.astype(np.float32)
        positions = np.concatenate([b.vertices[:, :3] for b in self.batches])
        if self.rest_bounds is None:
            self.rest_bounds = self.bounds
        self.bounds = np.array([positions.min(axis=0), positions.max(axis=0)], np.float64)
        self.pose_clip, self.pose_time = clip, float(time)
        self.version += 1

    @property
    def triangle_count(self) -> int:
        """Triangles over all batches."""
        return sum(b.triangle_count for b in self.batches)

    def sample_points(self, limit: int = 50_000) -> np.ndarray:
        """Up to `limit` vertex positions spread over the whole model, world units (for framing)."""
        positions = np.concatenate([b.world_positions(i) for b in self.batches
                                    for i in range(b.instance_count)])
        step = max(1, len(positions) // limit)
        return np.concatenate([positions[::step], self.bounds]).astype(np.float64)

    @property
    def centre(self) -> np.ndarray:
        """Centre of the bounding box, world units."""
        return (self.bounds[0] + self.bounds[1]) / 2

    @property
    def radius(self) -> float:
        """Radius of the bounding box's circumscribed sphere, world units."""
        return float(np.linalg.norm(self.bounds[1] - self.bounds[0]) / 2)

    @property
    def rest_radius(self) -> float:
        """`radius` in the pose the model was loaded in, world units: the scale that settings
        relative to the model's size (the AO radius "auto") use, so that an animation playing
        does not change them."""
        lo, hi = self.bounds if self.rest_bounds is None else self.rest_bounds
        return float(np.linalg.norm(hi - lo) / 2)
