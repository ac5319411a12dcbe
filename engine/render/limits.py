"""What one frame and one texture may allocate, checked before anything is allocated.

The format's own limit on image sizes (16384 a side) says nothing about what the driver and the
machine can hold: at 16384x8192 a frame's targets take gigabytes and the framebuffer comes out
incomplete, and a texture wider than the driver allows fails later with a misleading debug-group
error. So the driver's limits (`GL_MAX_TEXTURE_SIZE`, `GL_MAX_RENDERBUFFER_SIZE`,
`GL_MAX_VIEWPORT_DIMS`) and a memory estimate (every transient texture the frame's graph
declares, as if none shared memory, two per history resource, plus the output target and its
read-back) are checked first, each with its own one-line error.
"""

from __future__ import annotations

from typing import Any

from kurv.engine.errors import ParamError, SceneError


class FrameSizeError(SceneError):
    """A frame size the driver or `MAX_FRAME_BYTES` refuses (the session names the size's
    origin: the scene file, ``--size`` or the window)."""

MAX_FRAME_BYTES = 1 << 30  # GPU memory one frame's textures may take, at most (1 GiB)
TARGET_BYTES_PER_PIXEL = 4 + 4  # the RGBA8 output target, and its copy read back to the CPU


def driver_limits(ctx: Any) -> dict[str, int]:
    """The context's size limits in pixels: texture, renderbuffer, viewport width and height.

    GL pitfall: glGetIntegerv answers for the *current* context; with another one current (or
    none: a renderer closed since released its own) moderngl's `info` reads 0 for every limit
    and any size is refused. So `ctx` is made current first, as every renderer method does."""
    if hasattr(ctx, "__enter__"):
        ctx.__enter__()
    info = ctx.info
    viewport = info.get("GL_MAX_VIEWPORT_DIMS", (1 << 14, 1 << 14))
    return {"texture": int(info.get("GL_MAX_TEXTURE_SIZE", 1 << 14)),
            "renderbuffer": int(info.get("GL_MAX_RENDERBUFFER_SIZE", 1 << 14)),
            "viewport_width": int(viewport[0]), "viewport_height": int(viewport[1])}


def check_frame_size(ctx: Any, size: tuple[int, int]) -> None:
    """Raise ParamError when the driver cannot draw a frame of `size` (width, height)."""
    w, h = size
    limits = driver_limits(ctx)
    side = min(limits["texture"], limits["renderbuffer"])
    if w > min(side, limits["viewport_width"]) or h > min(side, limits["viewport_height"]):
        raise ParamError(f"size {w}x{h} is larger than this OpenGL driver allows "
                         f"({min(side, limits['viewport_width'])}x"
                         f"{min(side, limits['viewport_height'])}: GL_MAX_TEXTURE_SIZE, "
                         "GL_MAX_RENDERBUFFER_SIZE, GL_MAX_VIEWPORT_DIMS)")


def frame_bytes(graph: Any) -> int:
    """GPU memory of a declared frame: its transient textures (none shared) and the target."""
    compiled = graph.compile()
    textures = sum(desc.nbytes(desc.resolve(graph.size)) for desc in compiled.descs.values())
    # a history resource is two textures (last frame's, this frame's)
    textures += sum(2 * desc.nbytes(desc.resolve(graph.size))
                    for desc in compiled.history.values())
    return textures + TARGET_BYTES_PER_PIXEL * graph.size[0] * graph.size[1]


def check_frame_memory(graph: Any) -> None:
    """Raise ParamError when a declared frame would take more than `MAX_FRAME_BYTES`."""
    needed = frame_bytes(graph)
    if needed > MAX_FRAME_BYTES:
        w, h = graph.size
        raise ParamError(f"size {w}x{h} needs about {needed / 2**20:.0f} MiB of GPU memory for "
                         f"one frame, more than the {MAX_FRAME_BYTES >> 20} MiB kurv allows "
                         "(MAX_FRAME_BYTES); choose a smaller size")


def check_texture_size(ctx: Any, size: tuple[int, int], source: Any) -> None:
    """Raise SceneError (naming `source`) for a texture larger than the driver allows."""
    limit = driver_limits(ctx)["texture"]
    if max(size) > limit:
        raise SceneError(f"a {size[0]}x{size[1]} texture is larger than this OpenGL driver "
                         f"allows ({limit} a side, GL_MAX_TEXTURE_SIZE)", source)
