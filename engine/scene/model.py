"""Scenes ready to draw: world-space vertex batches on the CPU, and their GPU upload.

A model's node hierarchy is flattened at load time (engine/scene/gltf.py): every instance of a mesh
is transformed to world space and all primitives that share a base-colour texture are merged into
one `Batch`, so a model with hundreds of nodes draws in a handful of calls. Scenes are static, so
nothing is lost by baking the transforms.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import moderngl
import numpy as np
from PIL import Image

# Interleaved vertex layout: position (3), normal (3), uv (2), linear RGBA base colour (4).
VERTEX_FORMAT = "3f 3f 2f 4f"
VERTEX_ATTRIBUTES = ("in_position", "in_normal", "in_uv", "in_color")
FLOATS_PER_VERTEX = 12
SRGB8_ALPHA8 = 0x8C43  # GL internal format: the texture is sRGB-encoded, sampling linearises


@dataclass
class Batch:
    """Triangles drawn in one call: world-space vertices sharing one base-colour texture."""

    vertices: np.ndarray  # (n, 12) float32, VERTEX_FORMAT
    indices: np.ndarray  # (m, 3) uint32
    texture: Image.Image | None = None

    @property
    def triangle_count(self) -> int:
        """Number of triangles."""
        return len(self.indices)


@dataclass
class Scene:
    """A loaded model: draw batches plus what the camera and the UI need to know."""

    source: Path
    batches: list[Batch]
    bounds: np.ndarray  # (2, 3) min and max corner, world units
    node_count: int = 0
    mesh_count: int = 0
    info: dict[str, Any] = field(default_factory=dict)

    @property
    def triangle_count(self) -> int:
        """Triangles over all batches."""
        return sum(b.triangle_count for b in self.batches)

    def sample_points(self, limit: int = 50_000) -> np.ndarray:
        """Up to `limit` vertex positions spread over the whole model, world units (for framing)."""
        positions = np.concatenate([b.vertices[:, :3] for b in self.batches])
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


class GpuScene:
    """A scene's batches uploaded to one context, drawn by the G-buffer pass.

    Args:
        ctx: the moderngl context.
        scene: the CPU scene.
        white: a 1x1 white texture bound for batches without a texture.
    """

    def __init__(self, ctx: moderngl.Context, scene: Scene, white: moderngl.Texture):
        self.ctx = ctx
        self.scene = scene
        self._buffers = []
        for batch in scene.batches:
            vbo = ctx.buffer(np.ascontiguousarray(batch.vertices, dtype="f4"))
            ibo = ctx.buffer(np.ascontiguousarray(batch.indices, dtype="u4"))
            tex = _upload_texture(ctx, batch.texture) if batch.texture is not None else white
            self._buffers.append((vbo, ibo, tex, batch.triangle_count * 3))
        self._vaos: dict[int, list] = {}

    def draw(self, program: moderngl.Program, texture_uniform: str, unit: int = 0) -> None:
        """Draw every batch with `program`, binding each batch's texture to `unit`."""
        vaos = self._vaos.get(program.glo)
        if vaos is None:
            # skip_errors: a program may not use every attribute (a depth-only variant, say).
            vaos = [
                self.ctx.vertex_array(program, [(vbo, VERTEX_FORMAT, *VERTEX_ATTRIBUTES)], ibo,
                                      skip_errors=True)
                for vbo, ibo, _, _ in self._buffers
            ]
            self._vaos[program.glo] = vaos
        if texture_uniform in program:
            program[texture_uniform] = unit
        for vao, (_, _, tex, count) in zip(vaos, self._buffers, strict=True):
            tex.use(unit)
            vao.render(moderngl.TRIANGLES, vertices=count)

    @property
    def draw_calls(self) -> int:
        """Draw calls per frame."""
        return len(self._buffers)

    def release(self) -> None:
        """Free the GPU buffers and textures."""
        for vaos in self._vaos.values():
            for vao in vaos:
                vao.release()
        for vbo, ibo, tex, _ in self._buffers:
            vbo.release()
            ibo.release()
            if tex.size != (1, 1):
                tex.release()
        self._buffers.clear()
        self._vaos.clear()


def _upload_texture(ctx: moderngl.Context, image: Image.Image) -> moderngl.Texture:
    # trimesh flips glTF's v so that v = 0 is the image's bottom row (OpenGL convention),
    # and GL's first uploaded row is t = 0: upload bottom row first.
    rgba = image.convert("RGBA").transpose(Image.Transpose.FLIP_TOP_BOTTOM)
    tex = ctx.texture(rgba.size, 4, rgba.tobytes(), internal_format=SRGB8_ALPHA8)
    tex.build_mipmaps()
    tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
    tex.anisotropy = 8.0
    return tex
