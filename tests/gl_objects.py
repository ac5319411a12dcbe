"""Counting the live GL objects of a context, as GL itself sees them (for leak tests).

moderngl keeps no list of live objects, so this asks the driver: for each kind, a fresh probe
object's name is the highest name handed out so far (names are allocated upwards), and
``glIs<Kind>`` tells which of the names below it are alive. A program deleted while it is the
current program lives on until another is used (GL 4.5, section 7.3), so the count first makes
no program current.
"""

from __future__ import annotations

import ctypes

from kurv.engine.profiling.gl_queries import gl_loader

KINDS = {
    "texture": ("glIsTexture", lambda ctx: ctx.texture((1, 1), 1)),
    "buffer": ("glIsBuffer", lambda ctx: ctx.buffer(reserve=4)),
    "framebuffer": ("glIsFramebuffer", lambda ctx: ctx.framebuffer(
        color_attachments=[ctx.texture((1, 1), 1)])),
    "vertex_array": ("glIsVertexArray", lambda ctx: ctx.vertex_array(ctx.program(
        vertex_shader="#version 330\nvoid main() { gl_Position = vec4(0.0); }"), [])),
    "program": ("glIsProgram", lambda ctx: ctx.program(
        vertex_shader="#version 330\nvoid main() { gl_Position = vec4(0.0); }")),
    "sampler": ("glIsSampler", lambda ctx: ctx.sampler()),
}


def count_gl_objects(ctx) -> dict[str, int]:
    """Live objects per kind in `ctx` (which must be current)."""
    load = gl_loader(ctx)
    ctypes.CFUNCTYPE(None, ctypes.c_uint)(load("glUseProgram"))(0)
    counts = {}
    for kind, (function, make) in KINDS.items():
        is_alive = ctypes.CFUNCTYPE(ctypes.c_ubyte, ctypes.c_uint)(load(function))
        probe = make(ctx)
        top = getattr(probe, "glo", None) or probe._glo  # Sampler keeps it private
        _release(probe)
        counts[kind] = sum(1 for name in range(1, top + 64) if is_alive(name))
    return counts


def _release(obj) -> None:
    for attached in (*getattr(obj, "color_attachments", ()), getattr(obj, "program", None)):
        if attached is not None:
            attached.release()
    obj.release()
