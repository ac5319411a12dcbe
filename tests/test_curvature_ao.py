"""The curvature_ao shader against the numpy reference and a brute-force ray cast.

A test pass writes known (k_max, k_min) into ``curvature`` (and a zbuffer with geometry
everywhere), then curvature_ao's two-pass pipeline reads it and ``ao_raw`` is read back: one
pixel per case of a grid covering concave, convex, cylinder-like and saddle points.
"""

from __future__ import annotations

import numpy as np
import pytest

from kurv.effects import pipeline
from kurv.effects.curvature import CURVATURE
from kurv.effects.gbuffer import ZBUFFER, GBuffer
from kurv.effects.quadric_model import NO_CURVATURE, occlusion, raycast_occlusion
from kurv.engine.config import FrameConfig
from kurv.engine.params import Override
from kurv.engine.render.frame_declaration import Frame
from kurv.engine.render.graph import RenderGraph
from kurv.engine.render.renderer import texture_to_array
from kurv.engine.scene.camera import Camera

GRID = 24  # k values per axis: the image is GRID x GRID, one (k_max, k_min) case per pixel


def _curvature_grid(bound: float) -> np.ndarray:
    """(GRID, GRID, 2): row i, column j holds the curvatures (k_i, k_j) in descending order."""
    ks = np.linspace(-bound, bound, GRID)
    a, b = np.meshgrid(ks, ks, indexing="ij")
    return np.stack([np.maximum(a, b), np.minimum(a, b)], axis=-1).astype(np.float32)


def _shade(offscreen, curvature: np.ndarray, **params) -> np.ndarray:
    """ao_raw of curvature_ao's occlusion pass for these curvatures, row 0 at the top (the
    ``gbuffer`` pipeline reads curvature from whatever wrote it: here a pass of known values)."""
    rc, effects = offscreen.rc, offscreen.renderer.effects
    config = FrameConfig.defaults(pipeline()).with_layer(
        Override.each("curvature_ao", {"pipeline": "gbuffer", **params}))
    h, w = curvature.shape[:2]
    graph = RenderGraph((w, h))
    frame = Frame(graph, rc, effects, config, Camera(), None)
    texels = np.ascontiguousarray(curvature[::-1], dtype=np.float32).tobytes()  # GL rows go up

    def known_curvature(pc):
        pc.framebuffer.clear(depth=0.5)  # geometry everywhere for the depth test
        pc.framebuffer.color_attachments[0].write(texels)

    graph.add_pass("known_curvature", writes={"curvature": CURVATURE, "zbuffer": ZBUFFER},
                   run=known_curvature)
    effect = effects["curvature_ao"]
    ao = effect.add(frame, config.of("curvature_ao"),
                    GBuffer("zbuffer", extras={"curvature": "curvature"})).ao_raw
    graph.export(ao)
    textures = graph.execute(rc.ctx, offscreen.renderer.pool)
    return texture_to_array(textures[ao])


@pytest.mark.parametrize("mode", ["exact", "paper"])
@pytest.mark.parametrize(("bound", "radius"), [(4.0, 1.0), (30.0, 0.1), (12.0, 0.5)])
def test_shader_matches_the_numpy_reference(offscreen, gl, mode, bound, radius):
    k = _curvature_grid(bound)
    ao = _shade(offscreen, k, mode=mode, radius=radius)
    expected = occlusion(k[..., 0], k[..., 1], radius, mode=mode)
    assert expected.max() > 0.3 and (expected == 0).any()  # the grid spans open to occluded
    np.testing.assert_allclose(ao, expected, atol=0.002)


@pytest.mark.parametrize("quadrature", [1, 2, 8, 16])
def test_every_quadrature_size_matches_the_reference(offscreen, gl, quadrature):
    k = _curvature_grid(10.0)
    ao = _shade(offscreen, k, quadrature=quadrature, radius=0.5)
    expected = occlusion(k[..., 0], k[..., 1], 0.5, quadrature=quadrature)
    np.testing.assert_allclose(ao, expected, atol=0.002)


def test_exact_mode_matches_a_ray_cast_against_the_quadric(offscreen, gl):
    cases = np.array([[1, 1], [2, 0.5], [1, 0], [4, 0], [8, -2], [4, -4], [1, -8], [16, -1],
                      [3, 1], [-1, -1], [0, -3], [6, 6]], dtype=np.float32)
    radius = 0.8
    ao = _shade(offscreen, cases.reshape(1, -1, 2), radius=radius)[0]
    cast = np.array([raycast_occlusion(a, b, radius) for a, b in cases])
    assert cast.max() > 0.4
    np.testing.assert_allclose(ao, cast, atol=0.005)


def test_doubling_the_scale_equals_doubling_the_radius(offscreen, gl):
    k = _curvature_grid(6.0)
    for mode in ("exact", "paper"):
        scaled = _shade(offscreen, k, mode=mode, radius=0.3, curvature_scale=2.0)
        wider = _shade(offscreen, k, mode=mode, radius=0.6)
        np.testing.assert_array_equal(scaled, wider)
        expected = occlusion(k[..., 0], k[..., 1], 0.3, mode=mode, curvature_scale=2.0)
        np.testing.assert_allclose(scaled, expected, atol=0.002)
        narrower = _shade(offscreen, k, mode=mode, radius=0.3)
        assert (wider >= narrower).all() and (wider > narrower + 0.05).any()


def test_unknown_curvature_is_open(offscreen, gl):
    k = np.full((4, 4, 2), NO_CURVATURE, dtype=np.float32)
    for mode in ("exact", "paper"):
        ao = _shade(offscreen, k, mode=mode, radius=10.0, curvature_scale=100.0)
        assert np.all(ao == 0.0)
