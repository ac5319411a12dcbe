"""tools/demo/imgui_renderer.py: ImGui 1.92 draw data and textures, rendered with moderngl.

Shapes are drawn with ImGui's draw lists at known pixels into an offscreen framebuffer on the
shared headless context, and read back: exact colours, alpha blending, clipping, and the font
atlas texture that ImGui creates, grows and destroys through the renderer.
"""

from __future__ import annotations

import numpy as np
import pytest
from imgui_bundle import imgui

from kurv.engine.render.resources import release_framebuffer
from kurv.tools.demo.imgui_renderer import ImGuiRenderer, gather, ortho

W, H = 160, 120
BACKGROUND = (0.0, 0.0, 1.0, 1.0)


class Canvas:
    """An ImGui context, the renderer and a W x H RGBA8 target."""

    def __init__(self, ctx):
        self.ctx = ctx
        self.context = imgui.create_context()
        io = imgui.get_io()
        io.set_ini_filename("")
        io.display_size = imgui.ImVec2(W, H)
        io.delta_time = 1 / 60
        self.renderer = ImGuiRenderer(ctx)
        self.texture = ctx.texture((W, H), 4)
        self.fbo = ctx.framebuffer([self.texture])

    def draw(self, build) -> np.ndarray:
        """One ImGui frame whose content `build()` adds; the image, row 0 at the top."""
        imgui.new_frame()
        build(imgui.get_foreground_draw_list())
        imgui.render()
        self.fbo.use()
        self.fbo.clear(*BACKGROUND)
        self.renderer.render(imgui.get_draw_data())
        pixels = np.frombuffer(self.texture.read(), np.uint8).reshape(H, W, 4)
        return pixels[::-1].astype(int)

    def close(self) -> None:
        self.renderer.release()
        imgui.destroy_context(self.context)
        release_framebuffer(self.ctx, self.fbo)
        self.texture.release()


@pytest.fixture
def canvas(gl):
    c = Canvas(gl)
    yield c
    c.close()


def _colour(r, g, b, a=255) -> int:
    return imgui.color_convert_float4_to_u32(imgui.ImVec4(r / 255, g / 255, b / 255, a / 255))


def test_filled_rectangle_covers_exactly_its_pixels(canvas):
    image = canvas.draw(lambda dl: dl.add_rect_filled(imgui.ImVec2(10, 20), imgui.ImVec2(50, 40),
                                                      _colour(255, 0, 0)))
    inside = np.zeros((H, W), bool)
    inside[20:40, 10:50] = True  # ImGui pixel coordinates: y down from the top left
    assert np.all(image[inside] == [255, 0, 0, 255])
    assert np.all(image[~inside] == [0, 0, 255, 255])


def test_alpha_blends_over_the_frame(canvas):
    image = canvas.draw(lambda dl: dl.add_rect_filled(imgui.ImVec2(0, 0), imgui.ImVec2(W, H),
                                                      _colour(255, 0, 0, 128)))
    a = 128 / 255  # straight alpha: src * a + dst * (1 - a); alpha: a + 1 * (1 - a) = 1
    expected = [255 * a, 0, 255 * (1 - a), 255]
    assert np.abs(image.reshape(-1, 4) - expected).max() <= 1


def test_clip_rectangles_scissor(canvas):
    def build(dl):
        dl.push_clip_rect(imgui.ImVec2(30, 30), imgui.ImVec2(60, 50))
        dl.add_rect_filled(imgui.ImVec2(0, 0), imgui.ImVec2(W, H), _colour(0, 255, 0))
        dl.pop_clip_rect()

    image = canvas.draw(build)
    inside = np.zeros((H, W), bool)
    inside[30:50, 30:60] = True
    assert np.all(image[inside] == [0, 255, 0, 255])
    assert np.all(image[~inside] == [0, 0, 255, 255])


def test_font_atlas_is_created_and_updated_on_the_gpu(canvas):
    image = canvas.draw(lambda dl: dl.add_text(imgui.ImVec2(5, 5), _colour(255, 255, 255), "kurv"))
    assert (image[5:20, 5:40, 0] > 128).sum() > 20  # white glyph pixels over blue
    assert (image[40:, :, 0] == 0).all()
    atlas = _atlas(canvas)
    assert atlas.status == imgui.ImTextureStatus.ok
    assert atlas.tex_id in canvas.renderer.textures
    # A new size bakes new glyphs into the atlas (an update, or a larger atlas).
    canvas.draw(lambda dl: dl.add_text(imgui.get_font(), 41.0, imgui.ImVec2(5, 40),
                                       _colour(255, 255, 255), "AO 1.92"))
    atlas = _atlas(canvas)
    gpu = canvas.renderer.textures[atlas.tex_id]
    assert gpu.size == (atlas.width, atlas.height)
    cpu = atlas.get_pixels_array().reshape(atlas.height, atlas.width, 4)
    assert np.array_equal(np.frombuffer(gpu.read(), np.uint8).reshape(cpu.shape), cpu)


def test_release_destroys_the_textures(canvas):
    canvas.draw(lambda dl: dl.add_text(imgui.ImVec2(5, 5), _colour(255, 255, 255), "x"))
    atlas = _atlas(canvas)
    canvas.renderer.release()
    assert canvas.renderer.textures == {}
    assert atlas.status == imgui.ImTextureStatus.destroyed and atlas.tex_id == 0


def test_empty_display_draws_nothing(canvas):
    imgui.get_io().display_size = imgui.ImVec2(0, 0)
    image = canvas.draw(lambda dl: dl.add_rect_filled(imgui.ImVec2(0, 0), imgui.ImVec2(W, H),
                                                      _colour(255, 0, 0)))
    assert np.all(image == [0, 0, 255, 255])


def test_draw_lists_are_concatenated_with_rebased_indices(canvas):
    for _ in range(2):  # new windows size themselves in their first frame, unseen
        imgui.new_frame()
        for i, name in enumerate(("one", "two")):
            imgui.set_next_window_pos(imgui.ImVec2(10 + 70 * i, 10))
            imgui.begin(name)
            imgui.text(name)
            imgui.end()
        imgui.render()
    data = imgui.get_draw_data()
    vertices, indices, calls = gather(data, H)
    assert len(data.cmd_lists) >= 2
    assert len(vertices) == data.total_vtx_count * imgui.VERTEX_SIZE
    assert len(indices) == sum(c.count for c in calls) == data.total_idx_count
    assert indices.max() < data.total_vtx_count
    # Each call's triangles lie inside its clip rectangle (scissor is x, y from the bottom, w, h).
    positions = vertices.view(np.float32).reshape(-1, 5)[:, :2]
    for call in calls:
        x, y, w, h = call.scissor
        p = positions[indices[call.first:call.first + call.count]]
        assert p[:, 0].min() >= x - 1 and p[:, 0].max() <= x + w + 1
        assert p[:, 1].min() >= H - (y + h) - 1 and p[:, 1].max() <= H - y + 1


def test_ortho_maps_the_display_corners_to_clip_space():
    m = ortho(0, W, H, 0).reshape(4, 4).T  # stored column-major
    for (x, y), expected in (((0, 0), (-1, 1)), ((W, H), (1, -1)), ((W / 2, H / 2), (0, 0))):
        np.testing.assert_allclose((m @ [x, y, 0, 1])[:2], expected, atol=1e-6)


def _atlas(canvas):
    textures = [t for t in imgui.get_platform_io().textures
                if t.status != imgui.ImTextureStatus.destroyed]
    assert len(textures) == 1
    return textures[0]
