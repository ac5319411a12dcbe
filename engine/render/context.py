"""The OpenGL context and what every pass shares through it.

`create_headless_context()` makes a standalone OpenGL 3.3+ core context through EGL (Mesa
llvmpipe on a CPU-only machine, the vendor driver on a GPU), or raises a `ContextError` that says
which system packages are missing. `RenderContext` wraps a context with the shader library, the
per-frame uniform block (camera matrices, viewport, projection constants) and the full-screen
triangle every post pass draws.
"""

from __future__ import annotations

import struct

import moderngl
from pyglm import glm

from kurv.engine.errors import ContextError
from kurv.engine.render.shaders import FRAME_BINDING, ShaderLibrary

MIN_GL_VERSION = 330
NO_CONTEXT_HELP = (
    "install an OpenGL driver with EGL, e.g. on Debian/Ubuntu "
    "'apt-get install libegl1 libgl1-mesa-dri' (Mesa llvmpipe runs on any CPU)"
)


def create_headless_context(require: int = MIN_GL_VERSION) -> moderngl.Context:
    """A standalone OpenGL context through EGL, needing no display.

    Raises:
        ContextError: when no context of at least version `require` can be created.
    """
    try:
        ctx = moderngl.create_standalone_context(require=require, backend="egl")  # type: ignore[arg-type]  # moderngl's stub says dict
    except Exception as err:  # glcontext raises plain Exceptions with the EGL error in words
        reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        raise ContextError(
            f"cannot create an OpenGL {require // 100}.{require % 100 // 10} context "
            f"through EGL ({reason}); {NO_CONTEXT_HELP}"
        ) from None
    return ctx


def gl_info(ctx: moderngl.Context) -> dict[str, str]:
    """Renderer, vendor and version strings of a context."""
    info = ctx.info
    return {
        "renderer": info.get("GL_RENDERER", "?"),
        "vendor": info.get("GL_VENDOR", "?"),
        "version": info.get("GL_VERSION", "?"),
    }


# std140 layout of lib/frame_uniforms.glsl's `Frame` block: 4 mat4, 4 vec4, then the previous
# frame's view-projection (mat4) and the frame index (vec4).
FRAME_UBO_SIZE = 4 * 64 + 4 * 16 + 64 + 16


class RenderContext:
    """A moderngl context plus the state shared by all passes, which it owns and frees in
    `release` (the programs, the frame uniform block, the full-screen vertex arrays, the white
    texture); the context itself belongs to whoever created it.

    Args:
        ctx: the moderngl context (headless or a window's).
    """

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.shaders = ShaderLibrary(ctx)
        self.frame_ubo = ctx.buffer(reserve=FRAME_UBO_SIZE)
        # The frame's block for passes drawing into targets of another size (half-resolution
        # AO): made on first use in a frame, by size.
        self._frame_args: tuple | None = None
        self._frame_size: tuple[int, int] | None = None
        self._scaled_ubos: dict[tuple[int, int], moderngl.Buffer] = {}
        self._scaled_current: set[tuple[int, int]] = set()
        self._fullscreen: dict[int, moderngl.VertexArray] = {}
        self._white: moderngl.Texture | None = None
        self._released = False

    def set_frame_uniforms(
        self,
        view: glm.mat4,
        proj: glm.mat4,
        size: tuple[int, int],
        fov_y_deg: float,
        near: float,
        far: float,
        scene_radius: float,
        depth_range: tuple[float, float],
        prev_view_proj: glm.mat4 | None = None,
        frame_index: int = 0,
    ) -> None:
        """Upload the frame's uniform block (see shaders/lib/frame_uniforms.glsl for each
        field). `prev_view_proj`: the previous frame's projection x view (None: this frame's,
        as on the first frame after a history reset); `frame_index`: frames since the history
        began."""
        self._frame_args = (view, proj, fov_y_deg, near, far, scene_radius, depth_range,
                            prev_view_proj if prev_view_proj is not None else proj * view,
                            frame_index)
        self._frame_size = (int(size[0]), int(size[1]))
        self._scaled_current.clear()
        self.frame_ubo.write(self._frame_block(size))
        self.frame_ubo.bind_to_uniform_block(FRAME_BINDING)

    def _frame_block(self, size: tuple[int, int]) -> bytes:
        """The std140 bytes of the frame block for a target of pixel `size`."""
        assert self._frame_args is not None, "set_frame first"
        (view, proj, fov_y_deg, near, far, scene_radius, depth_range, prev_view_proj,
         frame_index) = self._frame_args
        w, h = size
        p00, p11 = proj[0][0], proj[1][1]
        p20, p21 = proj[2][0], proj[2][1]
        # View position from pixel uv and linear depth d: ((uv * xy + zw) * d, -d).
        proj_info = (2.0 / p00, 2.0 / p11, (p20 - 1.0) / p00, (p21 - 1.0) / p11)
        focal_px = 0.5 * h / glm.tan(glm.radians(fov_y_deg) * 0.5)
        return b"".join(
            m.to_bytes() for m in (proj, glm.inverse(proj), view, glm.inverse(view))
        ) + struct.pack(
            "16f",
            *proj_info,
            w, h, 1.0 / w, 1.0 / h,
            near, far, focal_px, scene_radius,
            depth_range[0], depth_range[1], 0.0, 0.0,
        ) + prev_view_proj.to_bytes() + struct.pack("4f", float(frame_index), 0.0, 0.0, 0.0)

    def draw_fullscreen(self, program: moderngl.Program,
                        size: tuple[int, int] | None = None) -> None:
        """Draw the full-screen triangle of shaders/fullscreen.vert with `program`.

        `size`: the pixel size of the target drawn into. When it is not the frame's (a pass at
        half resolution), the frame block of that size is bound for the draw (viewport, pixel
        size and focal length in pixels of the smaller image; the same camera), then the
        frame's own again.
        """
        vao = self._fullscreen.get(program.glo)
        if vao is None:
            vao = self.ctx.vertex_array(program, [])
            self._fullscreen[program.glo] = vao
        scaled = size is not None and self._frame_size is not None and \
            tuple(size) != self._frame_size
        if scaled:
            key = (int(size[0]), int(size[1]))  # type: ignore[index]
            ubo = self._scaled_ubos.get(key)
            if ubo is None:
                ubo = self._scaled_ubos[key] = self.ctx.buffer(reserve=FRAME_UBO_SIZE)
            if key not in self._scaled_current:
                ubo.write(self._frame_block(key))
                self._scaled_current.add(key)
            ubo.bind_to_uniform_block(FRAME_BINDING)
        vao.render(moderngl.TRIANGLES, vertices=3)
        if scaled:
            self.frame_ubo.bind_to_uniform_block(FRAME_BINDING)

    @property
    def white_texture(self) -> moderngl.Texture:
        """A 1x1 white texture, bound where a material has no base-colour texture."""
        if self._white is None:
            self._white = self.ctx.texture((1, 1), 4, b"\xff\xff\xff\xff")
        return self._white

    def release(self) -> None:
        """Free everything this object made in the context. Idempotent."""
        for vao in self._fullscreen.values():
            vao.release()
        self._fullscreen.clear()
        self.shaders.release()
        if self._white is not None:
            self._white.release()
            self._white = None
        for ubo in self._scaled_ubos.values():
            ubo.release()
        self._scaled_ubos.clear()
        if not self._released:
            self.frame_ubo.release()
            self._released = True
