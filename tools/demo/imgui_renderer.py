"""Draws ImGui's draw data with moderngl, for ImGui 1.92 (imgui-bundle 1.92 and newer).

Since ImGui 1.92 the renderer owns the textures ("RendererHasTextures"): the font atlas grows
while the program runs, and each frame ImGui lists the textures to create, update (sub-rectangles
of new glyphs) or destroy; every draw command names its texture through ``tex_ref``.
moderngl-window 3.1.1's integration predates this and fails on current imgui-bundle, so kurv
carries this small renderer instead. It knows nothing about windows: the caller feeds ImGui's
input (tools/demo/imgui_input.py) and calls `render()` with the bound framebuffer.

    renderer = ImGuiRenderer(ctx)           # after imgui.create_context()
    imgui.new_frame(); ...; imgui.render()
    renderer.render(imgui.get_draw_data())  # into the currently bound framebuffer
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import Any

import moderngl
import numpy as np
from imgui_bundle import imgui

from kurv.engine.render.uniforms import write_uniform

_VERTEX_SHADER = """
#version 330
// ImGui vertices: position in display pixels, atlas uv, colour (sRGB bytes, straight alpha).
uniform mat4 u_projection;
in vec2 in_position;
in vec2 in_uv;
in vec4 in_color;
out vec2 v_uv;
out vec4 v_color;
void main() {
    v_uv = in_uv;
    v_color = in_color;
    gl_Position = u_projection * vec4(in_position, 0.0, 1.0);
}
"""

_FRAGMENT_SHADER = """
#version 330
uniform sampler2D u_texture;
in vec2 v_uv;
in vec4 v_color;
out vec4 out_color;
void main() {
    out_color = v_color * texture(u_texture, v_uv);
}
"""

_INDEX_DTYPE = {2: np.uint16, 4: np.uint32}[imgui.INDEX_SIZE]


@dataclass(frozen=True)
class DrawCall:
    """One ImGui draw command, resolved to the frame's concatenated buffers.

    Attributes:
        first: offset of its first index in the frame's index buffer.
        count: number of indices.
        scissor: (x, y, width, height) in framebuffer pixels, GL convention (origin bottom left).
        texture: the GL name of its texture.
    """

    first: int
    count: int
    scissor: tuple[int, int, int, int]
    texture: int


class ImGuiRenderer:
    """Renders ImGui draw data with moderngl and keeps ImGui's textures on the GPU.

    Create it after ``imgui.create_context()``; it declares the backend capabilities
    (``renderer_has_textures``, ``renderer_has_vtx_offset``) on that context.

    Args:
        ctx: the moderngl context to draw with.
    """

    def __init__(self, ctx: moderngl.Context):
        self.ctx = ctx
        self.program = ctx.program(vertex_shader=_VERTEX_SHADER, fragment_shader=_FRAGMENT_SHADER)
        self.program["u_texture"] = 0
        self.textures: dict[int, moderngl.Texture] = {}
        self._vbo = ctx.buffer(reserve=1 << 16, dynamic=True)
        self._ibo = ctx.buffer(reserve=1 << 16, dynamic=True)
        self._vao = self._make_vao()
        io = imgui.get_io()
        io.backend_flags |= (imgui.BackendFlags_.renderer_has_textures
                             | imgui.BackendFlags_.renderer_has_vtx_offset)
        platform = imgui.get_platform_io()
        max_size = ctx.info["GL_MAX_TEXTURE_SIZE"]
        platform.renderer_texture_max_width = platform.renderer_texture_max_height = max_size

    def _make_vao(self) -> moderngl.VertexArray:
        return self.ctx.vertex_array(
            self.program, [(self._vbo, "2f 2f 4f1", "in_position", "in_uv", "in_color")],
            index_buffer=self._ibo, index_element_size=4)

    # -- textures --------------------------------------------------------------------------

    def update_textures(self, textures: Any) -> None:
        """Create, update or destroy the textures ImGui asks for (``ImTextureData`` list)."""
        for tex in textures:
            status = tex.status
            if status == imgui.ImTextureStatus.want_create:
                self._create(tex)
            elif status == imgui.ImTextureStatus.want_updates:
                self._update(tex)
            elif status == imgui.ImTextureStatus.want_destroy and tex.unused_frames > 0:
                self._destroy(tex)

    def _create(self, tex: Any) -> None:
        components = tex.bytes_per_pixel  # rgba32 -> 4, alpha8 -> 1
        texture = self.ctx.texture((tex.width, tex.height), components,
                                   tex.get_pixels_array().tobytes())
        # ImGui's atlas needs bilinear filtering (anti-aliased lines use its baked texels).
        texture.filter = (moderngl.LINEAR, moderngl.LINEAR)
        texture.repeat_x = texture.repeat_y = False
        if components == 1:
            texture.swizzle = "111R"  # alpha8: white with coverage as alpha
        self.textures[texture.glo] = texture
        tex.set_tex_id(texture.glo)
        tex.status = imgui.ImTextureStatus.ok

    def _update(self, tex: Any) -> None:
        texture = self.textures[tex.tex_id]
        pixels = tex.get_pixels_array().reshape(tex.height, tex.width, tex.bytes_per_pixel)
        for r in tex.updates:
            block = np.ascontiguousarray(pixels[r.y:r.y + r.h, r.x:r.x + r.w])
            texture.write(block.tobytes(), viewport=(r.x, r.y, r.w, r.h))
        tex.status = imgui.ImTextureStatus.ok

    def _destroy(self, tex: Any) -> None:
        texture = self.textures.pop(tex.tex_id, None)
        if texture is not None:
            texture.release()
        tex.set_tex_id(0)
        tex.status = imgui.ImTextureStatus.destroyed

    # -- drawing ---------------------------------------------------------------------------

    def render(self, draw_data: Any) -> None:
        """Draw one frame's ImGui draw data into the bound framebuffer.

        The framebuffer is display size times ``draw_data.framebuffer_scale`` pixels; nothing is
        drawn when that is empty (a minimised window). Leaves blending and scissoring off.
        """
        textures = draw_data.textures
        self.update_textures(textures if textures is not None else
                             imgui.get_platform_io().textures)
        fb_w, fb_h = framebuffer_size(draw_data)
        if fb_w <= 0 or fb_h <= 0 or draw_data.total_idx_count == 0:
            return
        vertices, indices, calls = gather(draw_data, fb_h)
        self._upload(vertices, indices)
        (x0, y0), (w, h) = draw_data.display_pos, draw_data.display_size
        write_uniform(self.program, "u_projection", ortho(x0, x0 + w, y0 + h, y0).tobytes())
        ctx = self.ctx
        ctx.viewport = (0, 0, fb_w, fb_h)
        ctx.enable_only(moderngl.BLEND)
        ctx.blend_equation = moderngl.FUNC_ADD  # type: ignore[assignment]  # stub: a pair
        ctx.blend_func = (moderngl.SRC_ALPHA, moderngl.ONE_MINUS_SRC_ALPHA,  # type: ignore[assignment]
                          moderngl.ONE, moderngl.ONE_MINUS_SRC_ALPHA)  # moderngl's stub: a pair
        try:
            for call in calls:
                texture = self.textures.get(call.texture)
                if texture is None:
                    raise KeyError(f"ImGui draws with texture {call.texture}, which this "
                                   "renderer did not create")
                texture.use(0)
                ctx.scissor = call.scissor
                self._vao.render(moderngl.TRIANGLES, vertices=call.count, first=call.first)
        finally:
            ctx.scissor = None
            ctx.blend_func = moderngl.DEFAULT_BLENDING  # type: ignore[assignment]  # as above
            ctx.disable(moderngl.BLEND)

    def _upload(self, vertices: np.ndarray, indices: np.ndarray) -> None:
        grown = False
        for name, data in (("_vbo", vertices), ("_ibo", indices)):
            buffer = getattr(self, name)
            if data.nbytes > buffer.size:
                buffer.release()
                setattr(self, name, self.ctx.buffer(reserve=_grow(data.nbytes), dynamic=True))
                grown = True
        if grown:
            self._vao.release()
            self._vao = self._make_vao()
        self._vbo.write(vertices)
        self._ibo.write(indices)

    def release(self) -> None:
        """Free the GL objects and tell ImGui its textures are gone (once; later calls do
        nothing)."""
        if self._vao is None:
            return
        for tex in imgui.get_platform_io().textures:
            if tex.tex_id in self.textures:
                self._destroy(tex)
        for texture in self.textures.values():
            texture.release()
        self.textures.clear()
        for obj in (self._vao, self._vbo, self._ibo, self.program):
            obj.release()
        self._vao = None  # type: ignore[assignment]  # released: render() must not run again


def framebuffer_size(draw_data: Any) -> tuple[int, int]:
    """The pixel size ImGui draws into: display size times framebuffer scale."""
    (w, h), (sx, sy) = draw_data.display_size, draw_data.framebuffer_scale
    return int(w * sx), int(h * sy)


def ortho(left: float, right: float, bottom: float, top: float) -> np.ndarray:
    """Column-major orthographic projection of display pixels to clip space (no depth)."""
    return np.array([
        [2.0 / (right - left), 0.0, 0.0, 0.0],
        [0.0, 2.0 / (top - bottom), 0.0, 0.0],
        [0.0, 0.0, -1.0, 0.0],
        [(right + left) / (left - right), (top + bottom) / (bottom - top), 0.0, 1.0],
    ], dtype="f4")


def gather(draw_data: Any, fb_height: int) -> tuple[np.ndarray, np.ndarray, list[DrawCall]]:
    """All draw lists in one vertex and one index array, and the draw calls into them.

    Indices are rebased onto the concatenated vertices (list base plus the command's
    ``vtx_offset``) as 32-bit values, so the frame needs one upload and no base-vertex draws
    whatever ImGui's index size. Commands whose clip rectangle is empty are dropped.
    """
    (ox, oy), (sx, sy) = draw_data.display_pos, draw_data.framebuffer_scale
    vertex_parts: list[np.ndarray] = []
    index_parts: list[np.ndarray] = []
    calls: list[DrawCall] = []
    base = first = 0
    for draw_list in draw_data.cmd_lists:
        vertices = _as_array(draw_list.vtx_buffer, imgui.VERTEX_SIZE, np.uint8)
        indices = _as_array(draw_list.idx_buffer, imgui.INDEX_SIZE, _INDEX_DTYPE)
        vertex_parts.append(vertices)
        for cmd in draw_list.cmd_buffer:
            if cmd.elem_count == 0:
                continue
            x0, y0, x1, y1 = cmd.clip_rect
            left, right = int((x0 - ox) * sx), int((x1 - ox) * sx)
            top, bottom = int((y0 - oy) * sy), int((y1 - oy) * sy)
            if right <= left or bottom <= top:
                continue
            part = indices[cmd.idx_offset:cmd.idx_offset + cmd.elem_count].astype(np.uint32)
            index_parts.append(part + np.uint32(base + cmd.vtx_offset))
            calls.append(DrawCall(first, cmd.elem_count,
                                  (left, fb_height - bottom, right - left, bottom - top),
                                  cmd.tex_ref.get_tex_id()))
            first += cmd.elem_count
        base += len(vertices) // imgui.VERTEX_SIZE
    vertices = np.concatenate(vertex_parts) if vertex_parts else np.zeros(0, np.uint8)
    indices = np.concatenate(index_parts) if index_parts else np.zeros(0, np.uint32)
    return vertices, indices, calls


def _as_array(vector: Any, item_size: int, dtype: Any) -> np.ndarray:
    """A copy of an ImVector's items as a flat numpy array (read through its data pointer)."""
    nbytes = vector.size() * item_size
    if nbytes == 0:
        return np.zeros(0, dtype)
    raw = (ctypes.c_ubyte * nbytes).from_address(vector.data_address())
    return np.frombuffer(raw, dtype=np.uint8).view(dtype).copy()


def _grow(nbytes: int) -> int:
    """Next power of two at or above `nbytes`, so buffers are reallocated rarely."""
    return 1 << max(16, (nbytes - 1).bit_length())
