"""A scene's batches uploaded to one GL context, drawn by the G-buffer and transparent passes.

`GpuScene` holds the vertex and index buffers and the textures of a CPU `Scene`
(engine/scene/model.py), one vertex array per program and batch, and rewrites the vertex buffers
when it sees the scene's `version` change (an animated model re-posed); an instanced batch also
gets a buffer of per-instance matrices and is drawn in one instanced call. `MaterialVariant`
names the shader features a batch's material needs.

Motion vectors need where each vertex was in the previous frame: an animated scene's
`GpuScene` keeps a second vertex stream, ``in_prev_position``, holding the positions drawn in
the previous frame (`begin_frame` moves them along once per frame); a static scene's previous
positions are its positions, read from the same buffer.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import moderngl
import numpy as np
from PIL import Image

from kurv.engine.errors import SceneError
from kurv.engine.render.limits import check_texture_size
from kurv.engine.scene.gltf_materials import MIRRORED_REPEAT, REPEAT
from kurv.engine.scene.model import (
    FLOATS_PER_NORMAL_MAPPED_VERTEX,
    NORMAL_MAPPED_ATTRIBUTES,
    NORMAL_MAPPED_FORMAT,
    VERTEX_ATTRIBUTES,
    VERTEX_FORMAT,
    Batch,
    Scene,
)

# Per instance of an instanced batch: its world matrix and normal matrix (`instance_rows`).
INSTANCE_FORMAT = "16f 9f/i"
INSTANCE_ATTRIBUTES = ("in_model", "in_normal_matrix")
SRGB8_ALPHA8 = 0x8C43  # GL internal format: the texture is sRGB-encoded, sampling linearises


class GpuScene:
    """A scene's batches uploaded to one context, drawn by the G-buffer pass.

    Args:
        ctx: the moderngl context.
        scene: the CPU scene.
        white: a 1x1 white texture bound for batches without a texture.
    """

    def __init__(self, ctx: moderngl.Context, scene: Scene, white: moderngl.Texture):
        self.ctx = ctx
        self.model = scene
        self._buffers: list[_GpuBatch] = []
        self._version = scene.version
        self._textures: list[moderngl.Texture] = []
        self._vaos: dict[tuple[int, int], Any] = {}
        # Animated scenes: per batch the positions drawn in the previous frame (a buffer of
        # 3 floats per vertex) and their CPU copy (what the vertex buffer holds now).
        self._prev: list[Any] = []
        self._drawn: list[np.ndarray] = []
        self._moving = False  # the previous positions differ from the current ones
        for batch in scene.batches:  # images the driver cannot hold are refused before upload
            for image in (batch.texture, batch.normal_texture, batch.emissive_texture,
                          batch.occlusion_texture):
                if image is not None:
                    check_texture_size(ctx, image.size, scene.source)
        ctx.error  # noqa: B018  (clears an error left by someone else)
        try:
            self._upload(ctx, scene, white)
            error = ctx.error
            if error != "GL_NO_ERROR":
                raise SceneError(f"the OpenGL driver refused the model's data ({error})",
                                 scene.source)
        except BaseException:
            self.release()  # nothing half-uploaded is left behind
            raise

    def _upload(self, ctx: moderngl.Context, scene: Scene, white: moderngl.Texture) -> None:
        textures: dict[tuple[int, Any, bool, bool], moderngl.Texture] = {}

        def texture(image: Image.Image | None, sampler: Any, srgb: bool = True,
                    tile: bool = False):
            if image is None:
                return white
            key = (id(image), sampler, srgb, tile)
            if key not in textures:
                textures[key] = _upload_texture(ctx, image, sampler, srgb, tile)
                self._textures.append(textures[key])
            return textures[key]

        for batch in scene.batches:
            vbo = ctx.buffer(np.ascontiguousarray(batch.vertices, dtype="f4"))
            ibo = ctx.buffer(np.ascontiguousarray(batch.indices, dtype="u4"))
            instances = None if batch.instances is None else ctx.buffer(
                instance_rows(batch.instances))
            mirror = mirrored_axes(batch.sampler if batch.texture is not None else None)
            normal_map = (texture(batch.normal_texture, batch.normal_sampler, srgb=False)
                          if batch.normal_texture is not None else None)
            self._buffers.append(_GpuBatch(
                vbo, ibo, texture(batch.texture, batch.sampler, tile=True),
                len(batch.indices) * 3,
                mirror, batch, normal_map,
                texture(batch.emissive_texture, batch.emissive_sampler),
                texture(batch.occlusion_texture, batch.occlusion_sampler, srgb=False),
                _uniform_color(batch.vertices), instances))
            if scene.animation is not None:
                positions = np.ascontiguousarray(batch.vertices[:, :3], dtype="f4")
                self._prev.append(ctx.buffer(positions))
                self._drawn.append(positions)

    def begin_frame(self) -> None:
        """Start a frame: the positions drawn in the last frame become the previous positions
        (``in_prev_position``), and a re-posed scene's new vertices are uploaded. Call once per
        frame, before drawing."""
        if not self._prev:
            return
        if self._version != self.model.version:
            for prev, drawn in zip(self._prev, self._drawn, strict=True):
                prev.write(drawn)
            self._update()
            self._moving = True
        elif self._moving:  # the pose held still: no motion any more
            self.reset_motion()

    def reset_motion(self) -> None:
        """Make the previous positions the current ones (after a camera cut: no motion)."""
        for prev, drawn in zip(self._prev, self._drawn, strict=True):
            prev.write(drawn)
        self._moving = False

    def _update(self) -> None:
        """Rewrite the vertex buffers after the scene was re-posed (same sizes)."""
        for b in self._buffers:
            b.vbo.write(np.ascontiguousarray(b.batch.vertices, dtype="f4"))
        if self._prev:
            self._drawn = [np.ascontiguousarray(b.batch.vertices[:, :3], dtype="f4")
                           for b in self._buffers]
        self._version = self.model.version

    def _vao(self, program: moderngl.Program, index: int, b: _GpuBatch, mapped: bool):
        key = (program.glo, index)
        if key not in self._vaos:
            if b.batch.vertices.shape[1] == FLOATS_PER_NORMAL_MAPPED_VERTEX:
                fmt = NORMAL_MAPPED_FORMAT if mapped else VERTEX_FORMAT + " 24x"
                attributes = NORMAL_MAPPED_ATTRIBUTES if mapped else VERTEX_ATTRIBUTES
            else:
                fmt, attributes = VERTEX_FORMAT, VERTEX_ATTRIBUTES
            content = [(b.vbo, fmt, *attributes)]
            if b.instances is not None:
                content.append((b.instances, INSTANCE_FORMAT, *INSTANCE_ATTRIBUTES))
            if "in_prev_position" in program:  # the motion-vector variant
                if self._prev:
                    content.append((self._prev[index], "3f", "in_prev_position"))
                else:  # static: the previous position is the position
                    stride = 4 * b.batch.vertices.shape[1]
                    content.append((b.vbo, f"3f {stride - 12}x", "in_prev_position"))
            # skip_errors: a program may not use every attribute (a depth-only variant, say).
            self._vaos[key] = self.ctx.vertex_array(program, content, b.ibo, skip_errors=True)
        return self._vaos[key]

    def draw(self, program_for: Callable[[MaterialVariant], moderngl.Program],
             texture_uniform: str, unit: int = 0) -> None:
        """Draw every opaque batch with the program `program_for` gives for its material's
        variant, binding each batch's texture to `unit`.

        A batch with a normal texture has it bound to `unit` + 1. Per batch it sets
        `u_alpha_cutoff` and `u_mirror_scale` (0.5 on an axis whose texture is a mirror tile)
        when the program has them, and culls back faces of single-sided batches. A program that
        writes the ``surface`` target gets the emissive and occlusion maps on `unit` + 2 and + 3.
        """
        if self._version != self.model.version:
            self._update()
        culling = False
        for index, b in enumerate(self._buffers):
            if b.batch.blend:
                continue  # drawn after the opaque surfaces (draw_blended)
            variant = b.variant
            prog = program_for(variant)
            mapped = variant.normal_map
            if texture_uniform in prog:
                prog[texture_uniform] = unit
            b.texture.use(unit)
            if mapped:
                b.normal_map.use(unit + 1)
                # (optimised out of a G-buffer variant that writes no shading normal)
                if "u_normal_map" in prog:
                    prog["u_normal_map"] = unit + 1
                    prog["u_normal_scale"] = b.batch.normal_scale
            if "u_emissive" in prog:
                b.emissive_map.use(unit + 2)
                b.occlusion_map.use(unit + 3)
                prog["u_emissive"] = b.batch.emissive
                prog["u_emissive_map"] = unit + 2
                prog["u_occlusion_map"] = unit + 3
                prog["u_occlusion_strength"] = b.batch.occlusion_strength
                if "u_surface_uv" in prog:
                    prog["u_surface_uv"] = b.batch.surface_uv
            if b.color is not None and "u_color" in prog:
                prog["u_color"] = b.color
            if "u_alpha_cutoff" in prog:
                prog["u_alpha_cutoff"] = b.batch.alpha_cutoff or 0.0
            if "u_mirror_scale" in prog:
                prog["u_mirror_scale"] = b.mirror_scale
            if b.batch.double_sided == culling:  # single-sided batches cull back faces
                culling = not b.batch.double_sided
                if culling:
                    self.ctx.enable(moderngl.CULL_FACE)
                else:
                    self.ctx.disable(moderngl.CULL_FACE)
            self._vao(prog, index, b, mapped).render(moderngl.TRIANGLES, vertices=b.count,
                                                     instances=b.batch.instance_count)
        if culling:
            self.ctx.disable(moderngl.CULL_FACE)

    def draw_blended(self, program: moderngl.Program, texture_uniform: str,
                     eye: tuple[float, float, float], unit: int = 0) -> None:
        """Draw the alpha BLEND batches with `program`, farthest batch first and each one's
        triangles sorted back to front from `eye` (world units; the index buffer is rewritten
        when the order changes)."""
        blended = [(i, b) for i, b in enumerate(self._buffers) if b.batch.blend]
        if not blended:
            return
        if self._version != self.model.version:
            self._update()
        eye_at = np.asarray(eye, dtype=np.float64)
        order = []
        for index, b in blended:
            v = b.batch.vertices[:, :3]
            centroids = v[b.batch.indices].mean(axis=1)
            distance = np.linalg.norm(centroids - eye_at, axis=1)
            order.append((float(distance.max()) if len(distance) else 0.0, index, b, distance))
        if texture_uniform in program:
            program[texture_uniform] = unit
        for _, index, b, distance in sorted(order, key=lambda o: -o[0]):
            sorted_indices = b.batch.indices[np.argsort(-distance, kind="stable")]
            b.ibo.write(np.ascontiguousarray(sorted_indices, dtype="u4"))
            b.texture.use(unit)
            if "u_mirror_scale" in program:
                program["u_mirror_scale"] = b.mirror_scale
            if b.batch.double_sided:
                self.ctx.disable(moderngl.CULL_FACE)
            else:
                self.ctx.enable(moderngl.CULL_FACE)
            self._vao(program, index, b, False).render(moderngl.TRIANGLES, vertices=b.count)
        self.ctx.disable(moderngl.CULL_FACE)

    @property
    def has_blended(self) -> bool:
        """Whether any batch is alpha BLEND (the frame then adds the transparent pass)."""
        return any(b.batch.blend for b in self._buffers)

    @property
    def has_emissive(self) -> bool:
        """Whether any batch emits light (the frame then has the G-buffer write ``surface``)."""
        return any(any(b.batch.emissive) for b in self._buffers)

    def release(self) -> None:
        """Free the GPU buffers and textures."""
        for vao in self._vaos.values():
            vao.release()
        for b in self._buffers:
            b.vbo.release()
            b.ibo.release()
            if b.instances is not None:
                b.instances.release()
        for prev in self._prev:
            prev.release()
        self._prev.clear()
        self._drawn.clear()
        for tex in self._textures:
            tex.release()
        self._buffers.clear()
        self._textures.clear()
        self._vaos.clear()


@dataclass
class _GpuBatch:
    vbo: Any
    ibo: Any
    texture: Any
    count: int  # indices drawn
    mirror: tuple[bool, bool]
    batch: Batch
    normal_map: Any = None
    emissive_map: Any = None
    occlusion_map: Any = None
    color: tuple[float, ...] | None = None  # the one vertex colour of the batch, if one
    instances: Any = None  # the per-instance buffer of an instanced batch (instance_rows)

    @property
    def mirror_scale(self) -> tuple[float, float]:
        """The base colour's uv scale: 0.5 on a mirrored axis, whose texture holds the image and
        its mirror (`mirror_tile`), else 1."""
        return (0.5 if self.mirror[0] else 1.0, 0.5 if self.mirror[1] else 1.0)

    @property
    def variant(self) -> MaterialVariant:
        """The shader features this batch's material needs."""
        return MaterialVariant(base_texture=self.batch.texture is not None,
                               vertex_color=self.color is None,
                               normal_map=self.normal_map is not None,
                               alpha_mask=bool(self.batch.alpha_cutoff),
                               mirror=any(self.mirror), instanced=self.instances is not None)


@dataclass(frozen=True)
class MaterialVariant:
    """The features of the scene's shaders a material needs, each a ``#define`` of the shader
    variant that draws it, so a plain material's draw carries none of their cost: a
    ``discard`` (alpha MASK) alone turns off a rasteriser's early depth test for every fragment
    of the draw."""

    base_texture: bool = False  # BASE_TEXTURE: a base-colour texture is sampled
    vertex_color: bool = False  # VERTEX_COLOR: colours vary per vertex (else one uniform)
    normal_map: bool = False  # NORMAL_MAP: tangent-space normal texture (extra attributes)
    alpha_mask: bool = False  # ALPHA_MASK: fragments below the material's alpha cutoff discarded
    mirror: bool = False  # MIRRORED_REPEAT: a mirrored-repeat wrap mode (uv scaled onto a tile)
    instanced: bool = False  # INSTANCED: vertices in mesh space, a matrix per instance

    def defines(self) -> dict[str, int]:
        r"""The ``#define``\ s that select this variant."""
        names = {"base_texture": "BASE_TEXTURE", "vertex_color": "VERTEX_COLOR",
                 "normal_map": "NORMAL_MAP", "alpha_mask": "ALPHA_MASK",
                 "mirror": "MIRRORED_REPEAT", "instanced": "INSTANCED"}
        return {define: 1 for field, define in names.items() if getattr(self, field)}


def _uniform_color(vertices: np.ndarray) -> tuple[float, ...] | None:
    """The batch's vertex colour (RGBA, the VERTEX_FORMAT columns 8-11) when every vertex has
    the same, else None: the G-buffer then takes it as a uniform, not a per-vertex output."""
    colors = vertices[:, 8:12]
    if len(colors) and np.all(colors == colors[0]):
        return tuple(float(c) for c in colors[0])
    return None


def instance_rows(matrices: np.ndarray) -> np.ndarray:
    """The per-instance attributes of `INSTANCE_FORMAT` for (k, 4, 4) world matrices M: M's
    columns (GLSL reads a mat4 attribute column by column), then the columns of the normal
    matrix, the cofactor matrix of M's linear part times the sign of its determinant (L^-T up
    to a positive factor, which the shader's normalize removes; the same matrix the CPU path
    uses, engine/scene/gltf_geometry.py transform_normals), (k, 25) float32."""
    m = np.asarray(matrices, dtype=np.float64)
    linear = m[:, :3, :3]
    cof = np.stack([np.cross(linear[:, 1], linear[:, 2]), np.cross(linear[:, 2], linear[:, 0]),
                    np.cross(linear[:, 0], linear[:, 1])], axis=1)
    cof *= np.sign(np.einsum("ki,ki->k", linear[:, 0], cof[:, 0]))[:, None, None]
    rows = np.concatenate([m.transpose(0, 2, 1).reshape(-1, 16),
                           cof.transpose(0, 2, 1).reshape(-1, 9)], axis=1)
    return np.ascontiguousarray(rows, dtype=np.float32)


def mirror_tile(image: Image.Image, mirror: tuple[bool, bool], limit: int) -> Image.Image:
    """`image` beside its mirror image along each mirrored axis (u: left | flipped, v: above |
    flipped): REPEAT of this tile over uv / 2 is MIRRORED_REPEAT of `image` over uv, texel for
    texel and, as the tile is one continuous texture, in every mip level and filter (the
    sampler's implicit derivatives never see a fold). A side that would pass the driver's
    `limit` (GL_MAX_TEXTURE_SIZE) is halved first."""
    w, h = image.size
    w2 = w if not mirror[0] or 2 * w <= limit else max(1, limit // 2)
    h2 = h if not mirror[1] or 2 * h <= limit else max(1, limit // 2)
    if (w2, h2) != (w, h):
        image = image.resize((w2, h2), Image.Resampling.BOX)
    if mirror[0]:
        tile = Image.new(image.mode, (2 * w2, h2))
        tile.paste(image, (0, 0))
        tile.paste(image.transpose(Image.Transpose.FLIP_LEFT_RIGHT), (w2, 0))
        image, w2 = tile, 2 * w2
    if mirror[1]:
        tile = Image.new(image.mode, (w2, 2 * h2))
        tile.paste(image, (0, 0))
        tile.paste(image.transpose(Image.Transpose.FLIP_TOP_BOTTOM), (0, h2))
        image = tile
    return image


def mirrored_axes(sampler: Any) -> tuple[bool, bool]:
    """Which axes of `sampler` (None: neither) wrap with MIRRORED_REPEAT."""
    if sampler is None:
        return (False, False)
    return (sampler.wrap_s == MIRRORED_REPEAT, sampler.wrap_t == MIRRORED_REPEAT)


def _upload_texture(ctx: moderngl.Context, image: Image.Image, sampler: Any,
                    srgb: bool = True, tile: bool = False) -> moderngl.Texture:
    # The loaders flip v so that v = 0 is the image's bottom row (OpenGL convention), and
    # GL's first uploaded row is t = 0: upload bottom row first. Colour textures are sRGB
    # (sampling linearises); normal maps hold linear values. With `tile` (the base colour, whose
    # uv the shaders scale by `mirror_scale`), a mirrored axis is uploaded as its mirror tile:
    # moderngl cannot set GL's MIRRORED_REPEAT. Other maps clamp on a mirrored axis.
    rgba = image.convert("RGBA").transpose(Image.Transpose.FLIP_TOP_BOTTOM)
    mirror = mirrored_axes(sampler) if tile else (False, False)
    if any(mirror):
        rgba = mirror_tile(rgba, mirror, int(ctx.info["GL_MAX_TEXTURE_SIZE"]))
    tex = ctx.texture(rgba.size, 4, rgba.tobytes(),
                      internal_format=SRGB8_ALPHA8 if srgb else None)
    if sampler is None:
        tex.build_mipmaps()
        tex.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
        tex.anisotropy = 8.0
        return tex
    # moderngl's filter constants are GL's enums, which glTF samplers use.
    if sampler.min_filter not in (moderngl.NEAREST, moderngl.LINEAR):
        tex.build_mipmaps()
        tex.anisotropy = 8.0
    tex.filter = (sampler.min_filter, sampler.mag_filter)
    # REPEAT or CLAMP_TO_EDGE in GL; a mirror tile's axis repeats.
    tex.repeat_x = sampler.wrap_s == REPEAT or mirror[0]
    tex.repeat_y = sampler.wrap_t == REPEAT or mirror[1]
    return tex
