"""Transient textures: descriptors and the pool that hands them out.

A `TextureDesc` is a frozen description (components, dtype, scale relative to the frame, depth,
filter). The `TexturePool` keeps textures keyed by (descriptor, pixel size): a texture released
after its last use in a frame is handed to the next pass that asks for the same key, and one left
idle for a few frames is freed together with the framebuffers that use it. Resizing the frame
therefore costs nothing but the allocation of the new sizes.

The pool talks to GL through an allocator (`GLAllocator`), so tests can use a fake one.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import moderngl

_BYTES = {"f1": 1, "f2": 2, "f4": 4}


@dataclass(frozen=True)
class TextureDesc:
    """What a transient texture looks like.

    Attributes:
        components: channels, 1 to 4 (ignored for depth textures).
        dtype: moderngl dtype: "f1" (8-bit unorm), "f2" (half float) or "f4" (float).
        scale: size relative to the frame (0.5 = half resolution), at least one pixel.
        depth: a depth attachment (32-bit float depth) instead of a colour texture.
        filter: "nearest" or "linear" sampling.
    """

    components: int = 4
    dtype: str = "f1"
    scale: float = 1.0
    depth: bool = False
    filter: str = "nearest"

    def __post_init__(self):
        if self.dtype not in _BYTES:
            raise ValueError(f"dtype must be one of {sorted(_BYTES)}, not {self.dtype!r}")
        if not 1 <= self.components <= 4:
            raise ValueError("components must be 1 to 4")
        if self.filter not in ("nearest", "linear"):
            raise ValueError("filter must be 'nearest' or 'linear'")
        if not 0 < self.scale <= 4:
            raise ValueError("scale must be in (0, 4]")

    def resolve(self, frame_size: tuple[int, int]) -> tuple[int, int]:
        """The pixel size of this texture in a frame of `frame_size`."""
        return (
            max(1, round(frame_size[0] * self.scale)),
            max(1, round(frame_size[1] * self.scale)),
        )

    def nbytes(self, size: tuple[int, int]) -> int:
        """GPU memory of one texture of this kind at `size` (pixel size), in bytes."""
        per_pixel = 4 if self.depth else self.components * _BYTES[self.dtype]
        return per_pixel * size[0] * size[1]

    def describe(self, frame_size: tuple[int, int]) -> str:
        """E.g. ``640x480 RG f2``."""
        w, h = self.resolve(frame_size)
        kind = "depth" if self.depth else "RGBA"[: self.components] if self.components > 1 else "R"
        return f"{w}x{h} {kind} {'f4' if self.depth else self.dtype}"


class GLAllocator:
    """Creates and frees moderngl textures and framebuffers for the pool."""

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx

    def create_texture(self, desc: TextureDesc, size: tuple[int, int]) -> moderngl.Texture:
        """A new texture for `desc` at `size`."""
        if desc.depth:
            tex = self.ctx.depth_texture(size)
            # moderngl depth textures default to a shadow-compare sampler; plain reads need none.
            tex.compare_func = ""
        else:
            tex = self.ctx.texture(size, desc.components, dtype=desc.dtype)
        f = moderngl.LINEAR if desc.filter == "linear" else moderngl.NEAREST
        tex.filter = (f, f)
        tex.repeat_x = tex.repeat_y = False
        return tex

    def create_framebuffer(self, colors: list[Any], depth: Any) -> moderngl.Framebuffer:
        """A framebuffer with `colors` as attachments 0..n and an optional depth attachment."""
        return self.ctx.framebuffer(color_attachments=colors, depth_attachment=depth)

    def free(self, obj: Any) -> None:
        """Release a texture or framebuffer."""
        if isinstance(obj, moderngl.Framebuffer):
            release_framebuffer(self.ctx, obj)
        else:
            obj.release()


def release_framebuffer(ctx: moderngl.Context, fbo: moderngl.Framebuffer) -> None:
    """Release `fbo`, first binding the default framebuffer if `fbo` is the bound one.

    moderngl re-binds the framebuffer it last bound after creating a new one; if that one was
    released, the re-bind of a deleted name raises GL_INVALID_OPERATION in a core context.
    """
    if ctx.fbo is fbo:
        ctx.detect_framebuffer(0).use()
    fbo.release()


@dataclass
class _Entry:
    texture: Any
    key: tuple
    nbytes: int
    in_use: bool = True
    idle_frames: int = 0


class TexturePool:
    """Hands out transient textures by descriptor and reuses them.

    Args:
        allocator: creates and frees the GL objects (`GLAllocator` or a test fake).
        max_idle_frames: free a texture after it has been unused this many whole frames.
    """

    def __init__(self, allocator: Any, max_idle_frames: int = 3):
        self.allocator = allocator
        self.max_idle_frames = max_idle_frames
        self._entries: list[_Entry] = []
        self._framebuffers: dict[tuple[int, ...], Any] = {}

    def acquire(self, desc: TextureDesc, size: tuple[int, int]) -> Any:
        """A texture matching `desc` at `size`, reused when a free one exists."""
        key = (desc, tuple(size))
        for e in self._entries:
            if not e.in_use and e.key == key:
                e.in_use, e.idle_frames = True, 0
                return e.texture
        entry = _Entry(self.allocator.create_texture(desc, tuple(size)), key, desc.nbytes(size))
        self._entries.append(entry)
        return entry.texture

    def release(self, texture: Any) -> None:
        """Give a texture back; its contents survive until the pool hands it out again."""
        for e in self._entries:
            if e.texture is texture:
                e.in_use = False
                return
        raise ValueError("texture does not belong to this pool")

    def framebuffer(self, colors: list[Any], depth: Any = None) -> Any:
        """A cached framebuffer for these attachments."""
        key = tuple(id(t) for t in colors) + (id(depth),)
        fbo = self._framebuffers.get(key)
        if fbo is None:
            fbo = self.allocator.create_framebuffer(list(colors), depth)
            self._framebuffers[key] = fbo
        return fbo

    def end_frame(self) -> None:
        """Count a frame; free textures idle too long, with their framebuffers."""
        keep = []
        for e in self._entries:
            if e.in_use:
                keep.append(e)
                continue
            e.idle_frames += 1
            if e.idle_frames > self.max_idle_frames:
                self.drop_framebuffers(e.texture)
                self.allocator.free(e.texture)
            else:
                keep.append(e)
        self._entries = keep

    def drop_framebuffers(self, texture: Any) -> None:
        """Free the cached framebuffers that use `texture` (before it is freed: its id may be
        reused by a later texture)."""
        for key in [k for k in self._framebuffers if id(texture) in k]:
            self.allocator.free(self._framebuffers.pop(key))

    def clear(self) -> None:
        """Free everything (on shutdown or context loss)."""
        for fbo in self._framebuffers.values():
            self.allocator.free(fbo)
        for e in self._entries:
            self.allocator.free(e.texture)
        self._framebuffers.clear()
        self._entries.clear()

    @property
    def texture_count(self) -> int:
        """Textures currently allocated (in use or idle)."""
        return len(self._entries)

    @property
    def allocated_bytes(self) -> int:
        """GPU memory of all allocated textures, in bytes."""
        return sum(e.nbytes for e in self._entries)
