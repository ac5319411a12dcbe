"""The shared depth-aware blur (effects/blur.py): synthetic inputs and a numpy reference.

Synthetic tests feed chosen ``depth`` and ``ao_raw`` arrays through a frame that has only an
upload pass and the blur's two passes, so the blur is checked on its own.
"""

from __future__ import annotations

import numpy as np
import pytest
from ao_helpers import check_params_reach, render_ao
from scipy import ndimage

from kurv.effects import pipeline
from kurv.effects.ao_common import AO_TEXTURE
from kurv.effects.blur import Blur, BlurParams
from kurv.effects.gbuffer import DEPTH
from kurv.engine.config import FrameConfig
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.graph import RenderGraph
from kurv.engine.render.renderer import texture_to_array
from kurv.engine.scene.camera import Camera

SIZE = (96, 64)


def blur_reference(ao, depth, radius=BlurParams.radius, sharpness=BlurParams.sharpness):
    """Both passes in numpy (the intermediate rounded to half floats, as in its texture)."""
    falloff = 1.0 / (2.0 * (radius / 2.0) ** 2)
    geometry = depth > 0
    safe_depth = np.where(geometry, depth, 1.0)

    def one_pass(a, axis):
        total, weight = a.astype(np.float64).copy(), np.ones_like(a, dtype=np.float64)
        for r in range(1, radius + 1):
            for side in (-r, r):
                tap_a = ndimage.shift(a, -side * np.eye(2)[axis], order=0, cval=0.0)
                tap_d = ndimage.shift(depth, -side * np.eye(2)[axis], order=0, cval=0.0)
                x = sharpness * (tap_d - depth) / safe_depth
                w = np.where(tap_d > 0, np.exp2(-r * r * falloff - x * x), 0.0)
                total += w * tap_a
                weight += w
        return np.where(geometry, total / weight, 0.0)

    horizontal = one_pass(ao, axis=1).astype(np.float16).astype(np.float32)
    return one_pass(horizontal, axis=0)


def run_blur(offscreen, depth, ao, **params):
    """Blur `ao` (occlusion, rows from the top) over `depth` with the renderer's blur effect."""
    rc, renderer = offscreen.rc, offscreen.renderer
    h, w = depth.shape
    graph = RenderGraph((w, h))

    def upload(pc):
        depth_texture, ao_texture = pc.framebuffer.color_attachments
        depth_texture.write(np.ascontiguousarray(depth[::-1], dtype=np.float32).tobytes())
        ao_texture.write(np.ascontiguousarray(ao[::-1], dtype=np.float16).tobytes())

    graph.add_pass("upload", writes={"depth": DEPTH, "ao_raw": AO_TEXTURE}, run=upload)
    config = FrameConfig.defaults(pipeline()).with_params("blur", params)
    camera = Camera()
    frame = Frame(graph, rc, renderer.effects, config, camera, None)
    graph.export(frame.effect(Blur).add(frame, "ao_raw", "depth"))
    rc.set_frame_uniforms(camera.view_matrix(), camera.projection(w / h), (w, h), camera.fov,
                 camera.near, camera.far, 1.0, (camera.near, camera.far))
    textures = graph.execute(rc.ctx, renderer.pool)
    assert [p.name for p in graph.compile().live] == ["upload", "blur_h", "blur_v"]
    return texture_to_array(textures["ao"])


def two_planes():
    """A sloped near plane on the left, a far plane on the right, background on top."""
    w, h = SIZE
    x = np.arange(w)[None, :].repeat(h, axis=0)
    depth = np.where(x < w // 2, 2.0 + 0.004 * x, 2.6).astype(np.float32)
    depth[:8] = 0.0
    return depth, x < w // 2


@pytest.mark.parametrize("radius", [1, 3, 8])
def test_constant_input_stays_constant(offscreen, gl, radius):
    depth, _ = two_planes()
    out = run_blur(offscreen, depth, np.full(depth.shape, 0.37), radius=radius)
    np.testing.assert_allclose(out[depth > 0], 0.37, atol=5e-4)  # a half-float step
    assert np.all(out[depth == 0] == 0)


def test_depth_edge_does_not_bleed(offscreen, gl):
    depth, near = two_planes()
    ao = np.where(near, 0.8, 0.1)
    out = run_blur(offscreen, depth, ao)
    geometry = depth > 0
    assert np.abs(out - 0.8)[near & geometry].max() < 0.05
    assert np.abs(out - 0.1)[~near & geometry].max() < 0.05
    # Without the depth term the same step bleeds across: the test can see a bleed.
    soft = run_blur(offscreen, depth, ao, sharpness=0.0)
    assert np.abs(soft - 0.8)[near & geometry].max() > 0.2


@pytest.mark.parametrize("radius, sharpness", [(3, 100.0), (5, 20.0)])
def test_matches_the_numpy_reference(offscreen, gl, radius, sharpness):
    depth, _ = two_planes()
    rng = np.random.default_rng(1)
    ao = rng.random(depth.shape).astype(np.float16).astype(np.float32)
    out = run_blur(offscreen, depth, ao, radius=radius, sharpness=sharpness)
    expected = blur_reference(ao, depth, radius, sharpness)
    np.testing.assert_allclose(out, expected, atol=2e-3)
    assert out[depth > 0].std() < 0.5 * ao[depth > 0].std()  # it does blur


@pytest.mark.parametrize("effect", ["ssao", "hbao"])
def test_box_corner_silhouette_does_not_bleed(render, effect):
    result = render_ao(render, "box_corner.toml", effect, ("ao_raw", "ao", "depth"),
                       radius=2.0, blur=True)
    raw, ao, depth = (result.arrays[k] for k in ("ao_raw", "ao", "depth"))
    geometry = depth > 0
    band = geometry & ndimage.binary_dilation(~geometry, iterations=3)
    assert np.all(ao[~geometry] == 0)  # nothing bleeds out onto the background
    expected = blur_reference(raw, depth)
    np.testing.assert_allclose(ao, expected, atol=2e-3)
    # Blurring the background's zeros in would have pulled the band down by more than 0.05.
    naive = blur_reference(raw, np.where(geometry, depth, depth[geometry].max()), sharpness=0.0)
    assert np.abs(naive - expected)[band].max() > 0.05


def test_blur_off_makes_ao_an_alias_of_ao_raw(render):
    result = render_ao(render, "box_corner.toml", "ssao", ("ao_raw", "ao"), radius=2.0,
                       blur=False)
    np.testing.assert_array_equal(result.arrays["ao"], result.arrays["ao_raw"])


def test_radius_variants_are_cached(offscreen, gl):
    depth, _ = two_planes()
    ao = np.full(depth.shape, 0.5)
    run_blur(offscreen, depth, ao, radius=3)
    count = offscreen.rc.shaders.cached
    run_blur(offscreen, depth, ao, radius=3, sharpness=10.0)  # a uniform: same program
    assert offscreen.rc.shaders.cached == count
    run_blur(offscreen, depth, ao, radius=6)
    run_blur(offscreen, depth, ao, radius=3)
    assert offscreen.rc.shaders.cached == count + 1


def test_every_parameter_reaches_scene_files_and_set(tmp_path):
    check_params_reach("blur", tmp_path)
