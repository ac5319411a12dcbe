"""The artefact measure and the temporal error of `kurv compare`, on known patterns."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from paths import SCENES

from kurv.effects import default_config
from kurv.engine.reference.metrics import ARTEFACT_SIGMA, ARTEFACT_TRUNCATE, artefact
from kurv.engine.reference.raytrace import RayScene, primary_hits
from kurv.engine.reference.regions import scored_pixels
from kurv.engine.reference.temporal import bilinear, orbit_cameras, temporal_error
from kurv.engine.scene.loader import load_model
from kurv.engine.scene.scene_file import SceneFile

SIZE = (96, 72)


@cache
def _orbit(name: str, views: int, step: float = 1.0):
    scene_file = SceneFile.load(SCENES / name, default_config())
    model = load_model(scene_file.model)
    camera = scene_file.resolve_camera(model, SIZE[0] / SIZE[1])
    cameras = orbit_cameras(camera, views, step)
    rays = RayScene.from_scene(model)
    hits = [primary_hits(rays, c, SIZE) for c in cameras]
    scored = [scored_pixels(h, c, SIZE, 0.5) for h, c in zip(hits, cameras, strict=True)]
    return cameras, hits, scored


def test_a_checkerboard_error_is_all_artefact():
    # e = a (-1)^(x + y): the separable 5x5 Gaussian of it is e s², with s the alternating sum
    # of the 1D kernel, so e - G(e) = e (1 - s²) away from the edge.
    a = 0.1
    y, x = np.mgrid[0:40, 0:40]
    estimate = a * (-1.0) ** (x + y)
    geometry = np.ones_like(estimate, dtype=bool)
    mask = np.zeros_like(geometry)
    mask[5:-5, 5:-5] = True
    taps = np.arange(-2, 3)
    kernel = np.exp(-0.5 * (taps / ARTEFACT_SIGMA) ** 2)
    kernel /= kernel.sum()
    assert ARTEFACT_TRUNCATE * ARTEFACT_SIGMA == 2  # the 5-tap kernel above
    s = float(np.sum(kernel * (-1.0) ** taps))
    value = artefact(estimate, np.zeros_like(estimate), geometry, mask)
    assert value == pytest.approx(a * (1 - s * s), rel=1e-9)


def test_a_smooth_error_is_no_artefact():
    y, x = np.mgrid[0:40, 0:40]
    ramp = 0.002 * x + 0.001 * y  # linear: the symmetric filter leaves it unchanged
    geometry = np.ones_like(ramp, dtype=bool)
    mask = np.zeros_like(geometry)
    mask[5:-5, 5:-5] = True
    assert artefact(ramp, np.zeros_like(ramp), geometry, mask) == pytest.approx(0.0, abs=1e-12)
    # The background neither adds nor dilutes: a constant error next to a hole stays smooth.
    geometry[:, :10] = False
    assert artefact(np.full_like(ramp, 0.3), np.zeros_like(ramp), geometry,
                    mask & geometry) == pytest.approx(0.0, abs=1e-12)


def test_orbit_cameras_turn_one_degree_about_the_target():
    cameras, _, _ = _orbit("plane.toml", 4)
    assert cameras[0] is not None
    target = np.asarray(cameras[0].target)
    offsets = [np.asarray(c.eye) - target for c in cameras]
    for a, b in zip(offsets, offsets[1:], strict=False):
        assert np.linalg.norm(b) == pytest.approx(np.linalg.norm(a), rel=1e-12)
        angle = math.degrees(math.acos(np.dot(a, b) / (np.linalg.norm(a) * np.linalg.norm(b))))
        assert angle == pytest.approx(1.0, abs=1e-6)


def test_bilinear_is_exact_on_a_plane():
    y, x = np.mgrid[0:10, 0:12].astype(float)
    image = 3 * x - 2 * y + 1
    row, col = np.array([0.25, 4.5, 8.9]), np.array([0.75, 10.5, 3.2])
    np.testing.assert_allclose(bilinear(image, row, col), 3 * col - 2 * row + 1)


def test_an_error_on_the_surface_does_not_count_but_one_on_the_screen_does():
    # 10 degrees apart, so that the screen-fixed pattern moves by pixels at this size.
    cameras, hits, scored = _orbit("box_corner.toml", 3, 10.0)
    zeros = [np.zeros(SIZE[::-1]) for _ in cameras]
    # An error that is a smooth function of the world point moves with the surface.
    attached = [0.05 * np.sin(6.0 * h.points[..., 0]) * np.cos(5.0 * h.points[..., 2])
                for h in hits]
    on_surface = temporal_error(attached, zeros, hits, cameras, scored, SIZE)
    # The same pattern fixed on the screen (view 0's, in every view) crawls over the surface.
    fixed = [attached[0]] * len(cameras)
    on_screen = temporal_error(fixed, zeros, hits, cameras, scored, SIZE)
    assert on_surface is not None and on_screen is not None
    assert on_surface < 0.1 * on_screen
    assert on_screen > 1e-3
    # An effect equal to the reference in every view has no temporal error.
    assert temporal_error(zeros, zeros, hits, cameras, scored, SIZE) == 0.0


def test_no_pair_no_temporal_error():
    cameras, hits, scored = _orbit("plane.toml", 2)
    zeros = [np.zeros(SIZE[::-1])]
    assert temporal_error(zeros, zeros, hits[:1], cameras[:1], scored[:1], SIZE) is None
