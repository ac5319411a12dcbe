"""Error metrics and the scored regions, on known inputs and on the box corner's geometry."""

from __future__ import annotations

import math
from functools import cache

import numpy as np
import pytest
from paths import SCENES

from kurv.effects import default_config
from kurv.engine.reference.metrics import error_stats, evaluate, masked_ssim
from kurv.engine.reference.raytrace import RayScene, primary_hits
from kurv.engine.reference.regions import (
    BORDER_CAP,
    REACH,
    REGIONS,
    classify,
    focal_pixels,
    scored_pixels,
)
from kurv.engine.scene.loader import load_model
from kurv.engine.scene.scene_file import SceneFile

SMOOTH, CREASE, CONTACT = (1 + REGIONS.index(r) for r in ("smooth", "crease", "contact"))


@cache
def _hits(name: str, size: tuple[int, int]):
    scene_file = SceneFile.load(SCENES / name, default_config())
    model = load_model(scene_file.model)
    camera = scene_file.resolve_camera(model, size[0] / size[1])
    return primary_hits(RayScene.from_scene(model), camera, size), camera


def _ao_like(shape, seed=0):
    """A smooth random image in [0, 0.8], like an AO buffer."""
    rng = np.random.default_rng(seed)
    coarse = rng.random((shape[0] // 8 + 2, shape[1] // 8 + 2))
    y, x = np.mgrid[0:shape[0], 0:shape[1]] / 8.0
    return 0.8 * coarse[y.astype(int), x.astype(int)] * (0.5 + 0.5 * np.sin(x + y))


def test_identical_images_have_no_error():
    reference = _ao_like((48, 64))
    labels = np.full(reference.shape, SMOOTH, dtype=np.uint8)
    labels[:, 40:] = CONTACT
    scores = evaluate(reference.copy(), reference, labels, np.ones(reference.shape, bool))
    assert scores["mae"] == 0 and scores["rmse"] == 0 and scores["bias"] == 0
    assert scores["ssim"] == pytest.approx(1.0)
    assert scores["regions"]["smooth"] == {"mae": 0.0, "rmse": 0.0, "bias": 0.0}
    assert scores["regions"]["crease"] == {"mae": None, "rmse": None, "bias": None}


def test_a_known_offset_is_the_bias():
    reference = _ao_like((48, 64))
    labels = np.full(reference.shape, SMOOTH, dtype=np.uint8)
    labels[:, :10] = 0  # not scored: its error must not count
    labels[30:, 10:] = CREASE
    estimate = reference + 0.1
    estimate[:, :10] = 1.0
    estimate[30:, 10:] -= 0.15  # the crease region under-occludes by 0.05
    scores = evaluate(estimate, reference, labels, np.ones(reference.shape, bool))
    smooth, crease = scores["regions"]["smooth"], scores["regions"]["crease"]
    assert smooth["bias"] == pytest.approx(0.1) and smooth["mae"] == pytest.approx(0.1)
    assert smooth["rmse"] == pytest.approx(0.1)
    assert crease["bias"] == pytest.approx(-0.05) and crease["mae"] == pytest.approx(0.05)
    n_smooth, n_crease = np.count_nonzero(labels == SMOOTH), np.count_nonzero(labels == CREASE)
    mean = (0.1 * n_smooth - 0.05 * n_crease) / (n_smooth + n_crease)
    assert scores["bias"] == pytest.approx(mean)
    assert scores["rmse"] == pytest.approx(
        math.sqrt((0.01 * n_smooth + 0.0025 * n_crease) / (n_smooth + n_crease)))
    assert scores["ssim"] < 1


def test_ssim_falls_with_noise_and_ignores_the_background():
    reference = _ao_like((64, 64))
    geometry = np.zeros(reference.shape, bool)
    geometry[8:56, 8:56] = True
    noisy = reference + np.random.default_rng(2).normal(0, 0.05, reference.shape)
    assert masked_ssim(noisy, reference, geometry, geometry) < 0.9
    # Whatever an effect writes on the background does not change the score.
    junk = np.where(geometry, reference, 0.7)
    assert masked_ssim(junk, reference, geometry, geometry) == pytest.approx(1.0)


def test_an_empty_selection_scores_none():
    a = np.zeros((8, 8))
    assert error_stats(a, a, np.zeros((8, 8), bool)) == {"mae": None, "rmse": None,
                                                          "bias": None}


def test_scored_pixels_leave_out_a_border_as_wide_as_the_radius():
    # The plane fills the view at depth 2: r_px = r f / 2 on every pixel.
    size, radius = (64, 48), 0.2
    hits, camera = _hits("plane.toml", size)
    border = radius * focal_pixels(camera, size) / 2
    assert border < BORDER_CAP * 48
    scored = scored_pixels(hits, camera, size, radius)
    ys, xs = np.nonzero(scored)
    assert xs.min() + 0.5 >= border and size[0] - (xs.max() + 0.5) >= border
    assert ys.min() + 0.5 >= border and size[1] - (ys.max() + 0.5) >= border
    assert xs.min() + 0.5 - border < 1 and ys.min() + 0.5 - border < 1  # no wider than that


def test_box_corner_regions_follow_its_creases():
    # Floor y = 0 and walls x = 0, z = 0 of side 4 seen from outside: creases along the three
    # axes, and no surface in front of another (silhouettes against the background occlude
    # nothing), so no contact region.
    size, radius = (160, 120), 0.8
    hits, camera = _hits("box_corner.toml", size)
    labels = classify(hits, camera, size, radius)
    p = hits.points
    to_axis = np.min(np.stack([np.linalg.norm(p[..., [1, 2]], axis=-1),
                               np.linalg.norm(p[..., [0, 2]], axis=-1),
                               np.linalg.norm(p[..., [0, 1]], axis=-1)]), axis=0)
    scored = labels > 0
    margin = 0.1  # a pixel or two at this size
    reach = REACH * radius
    crease, smooth = scored & (to_axis < reach - margin), scored & (to_axis > reach + margin)
    assert min(crease.sum(), smooth.sum()) > 500
    assert np.mean(labels[crease] == CREASE) > 0.99
    assert np.mean(labels[smooth] == SMOOTH) > 0.99
    assert not np.any(labels == CONTACT)


def test_a_convex_object_alone_is_smooth():
    size = (96, 72)
    hits, camera = _hits("sphere_outside.toml", size)
    labels = classify(hits, camera, size, radius=0.5)
    assert np.count_nonzero(labels) > 1000
    assert np.all(labels[labels > 0] == SMOOTH)


def _step(gap: float, size=(96, 72)):
    """Synthetic hits: a wall facing the camera at depth 4 with a square panel `gap` in front."""
    from kurv.engine.reference.raytrace import SurfaceHits, camera_rays
    from kurv.engine.scene.camera import Camera

    camera = Camera(eye=(0.0, 0.0, 4.0), target=(0.0, 0.0, 0.0), fov=50.0)
    w, h = size
    _, directions, _ = camera_rays(camera, size)
    depth = np.full((h, w), 4.0)
    depth[h // 5: 4 * h // 5, w // 5: 4 * w // 5] = 4.0 - gap
    t = depth / -directions[..., 2]  # the camera looks down -z
    points = np.asarray(camera.eye) + directions * t[..., None]
    normals = np.broadcast_to([0.0, 0.0, 1.0], points.shape).copy()
    mask = np.ones((h, w), bool)
    return SurfaceHits(mask, points, normals, depth, np.zeros((h, w), int)), camera, size


@pytest.mark.parametrize("gap", [0.2, 2.0])
def test_contact_lies_around_surfaces_in_front(gap):
    # Around a panel in front of a wall, the wall behind the panel's edge is contact (within
    # REACH radii of the edge); the panel is contact too only when the gap is under the radius.
    radius, margin = 0.4, 0.05  # margin: two pixels at this size
    reach = REACH * radius
    hits, camera, size = _step(gap, (192, 144))
    labels = classify(hits, camera, size, radius)
    panel = hits.depth < 4.0
    x, y = np.abs(hits.points[..., 0]), np.abs(hits.points[..., 1])
    # The panel's half-sizes on its own plane, and where the wall's visible part begins.
    panel_x, panel_y = x[panel].max(), y[panel].max()
    wall_x, wall_y = x[~panel & (y < 0.1)].min(), y[~panel & (x < 0.1)].min()

    def outside(half_x, half_y):  # distance in the plane from the rectangle
        return np.hypot(np.maximum(x - half_x, 0), np.maximum(y - half_y, 0))

    def inside(half_x, half_y):  # distance in the plane to the rectangle's boundary
        return np.minimum(half_x - x, half_y - y)

    scored = labels > 0
    ring = scored & ~panel & (outside(wall_x, wall_y) < reach - margin)
    far = scored & ~panel & (outside(wall_x, wall_y) > reach + margin)
    inner = scored & panel & (inside(panel_x, panel_y) > reach + margin)
    rim = scored & panel & (inside(panel_x, panel_y) < reach - margin)
    assert min(ring.sum(), far.sum(), inner.sum(), rim.sum()) > 50
    assert np.all(labels[ring] == CONTACT) and np.all(labels[far] == SMOOTH)
    assert np.all(labels[inner] == SMOOTH)
    assert np.all(labels[rim] == (CONTACT if gap < radius else SMOOTH))


def test_the_regions_do_not_change_with_the_scale_of_the_scene():
    # Every threshold is relative to the radius or the pixel footprint: the same scene ten
    # times larger, seen from ten times farther, with ten times the radius, is split the same.
    from kurv.engine.reference.raytrace import SurfaceHits
    from kurv.engine.scene.camera import Camera

    size, radius = (160, 120), 0.4
    hits, camera = _hits("box_corner.toml", size)
    big = SurfaceHits(hits.mask, hits.points * 10, hits.normals, hits.depth * 10,
                      hits.triangles)
    far = Camera(eye=tuple(10 * np.asarray(camera.eye)), target=tuple(10 * np.asarray(
        camera.target)), up=camera.up, fov=camera.fov, near=camera.near * 10,
        far=camera.far * 10)
    labels = classify(hits, camera, size, radius)
    np.testing.assert_array_equal(classify(big, far, size, 10 * radius), labels)


@pytest.mark.parametrize("size", [(320, 240), (640, 480)])
def test_every_region_holds_pixels_on_the_dragon_at_its_default_radius(size):
    # The check case of docs/quality.md (the thresholds were tuned on the bunny and armadillo):
    # the default scene at its own radius has smooth, crease and contact pixels, none of them
    # nearly all (it was 0 % smooth, 4 % crease, 96 % contact before the thresholds were made
    # relative to the radius).
    scene = SceneFile.load(SCENES / "default.toml", default_config())
    hits, camera = _hits("default.toml", size)
    radius = float(scene.config.settings.radius)
    counts = np.bincount(classify(hits, camera, size, radius).ravel(), minlength=4)[1:]
    shares = counts / counts.sum()
    assert counts.min() > 0.01 * counts.sum(), dict(zip(REGIONS, shares, strict=True))
    assert shares.max() < 0.8, dict(zip(REGIONS, shares, strict=True))
