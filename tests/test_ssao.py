"""SSAO (effects/ssao.py) on the analytic scenes, against a numpy re-evaluation of its estimator.

The reference takes the effect's own kernel and noise tile and tests each kernel point against
the exact first surface along its view ray, so it is the estimator without the depth buffer's
pixels: agreement shows that the texel handling adds no error of its own.
"""

from __future__ import annotations

import numpy as np
from ao_helpers import (
    WIDE_FROM_CENTRE,
    check_params_reach,
    facing,
    frustum_margin,
    pixels_of,
    render_ao,
    tile_means,
    view_rays,
)

from kurv.effects.ao_common import NOISE_TILE, rotation_tile
from kurv.effects.ssao import NOISE_SEED, SSAOParams, hemisphere_kernel
from kurv.engine.scene.camera import Camera

EXPORTS = ("ao_raw", "ao", "depth", "normal")


def orthonormal_basis(n):
    """Duff et al. 2017, as in shaders/ssao.frag."""
    s = np.where(n[..., 2] >= 0, 1.0, -1.0)
    a = -1.0 / (s + n[..., 2])
    c = n[..., 0] * n[..., 1] * a
    t = np.stack([1 + s * n[..., 0] ** 2 * a, s * c, -s * n[..., 0]], axis=-1)
    b = np.stack([c, s + n[..., 1] ** 2 * a, -n[..., 1]], axis=-1)
    return t, b


def ssao_reference(result, first_hit_depth, radius, bias=SSAOParams.bias, samples=16):
    """Per-pixel SSAO occlusion with exact scene depths.

    Args:
        result: a render with the depth and normal arrays (and its camera).
        first_hit_depth: view-space points (..., 3) -> linear depth of the first surface on the
            ray from the eye through each point (0 where the ray hits nothing).
        bias: a fraction of the radius, as ``ssao.bias`` is.
    """
    depth, normal = result.arrays["depth"], result.arrays["normal"]
    h, w = depth.shape
    camera = result.camera
    p = view_rays(camera, (w, h)) * depth[..., None]
    n = normal / np.maximum(np.linalg.norm(normal, axis=-1, keepdims=True), 1e-9)
    tile = rotation_tile(NOISE_SEED)
    rows_from_bottom = h - 1 - np.arange(h)
    rot = tile[(rows_from_bottom % NOISE_TILE)[:, None], (np.arange(w) % NOISE_TILE)[None, :]]
    cos, sin = rot[..., 0:1], rot[..., 1:2]
    t, b = orthonormal_basis(n)
    frame = np.stack([cos * t + sin * b, cos * b - sin * t, n], axis=-2)  # (h, w, 3, 3)
    points = p[:, :, None] + radius * np.einsum("kj,hwjc->hwkc", hemisphere_kernel(samples),
                                                frame)
    tan = np.tan(np.radians(camera.fov) / 2)
    in_front = points[..., 2] < 0
    z = np.where(in_front, -points[..., 2], 1.0)
    on_screen = in_front & (np.abs(points[..., 0] / z) < tan * w / h) & (
        np.abs(points[..., 1] / z) < tan)
    scene_d = first_hit_depth(points)
    occluded = (on_screen & (scene_d > 0) & (np.abs(depth[..., None] - scene_d) < radius)
                & (scene_d <= z - bias * radius))
    return np.where(depth > 0, occluded.mean(axis=-1), 0.0)


def sphere_from_centre(points):
    """The unit sphere around the eye: every ray meets it at distance 1."""
    return -points[..., 2] / np.linalg.norm(points, axis=-1)


def box_corner_from(camera: Camera, side: float = 4.0):
    """First-hit depths of the box corner (floor y = 0, walls x = 0 and z = 0, side 4)."""
    eye = np.asarray(camera.eye, float)
    to_world = np.linalg.inv(np.array(camera.view_matrix().to_list()).T)[:3, :3]

    def first_hit_depth(points):
        u = points @ to_world.T  # world direction of the ray through each point (λ = 1 at it)
        best = np.full(points.shape[:-1], np.inf)
        for axis in range(3):
            with np.errstate(divide="ignore", invalid="ignore"):
                lam = -eye[axis] / u[..., axis]
            hit = eye + lam[..., None] * u
            inside = np.all((hit > -1e-6) & (hit < side + 1e-6), axis=-1) & (lam > 0)
            best = np.where(inside & (lam < best), lam, best)
        return -np.where(np.isfinite(best), best, 0.0) * points[..., 2]

    return first_hit_depth


def test_box_corner_matches_the_estimator_and_grows_toward_edge_and_vertex(render):
    radius = 1.5
    result = render_ao(render, "box_corner.toml", "ssao", EXPORTS, radius=radius, blur=False)
    a = result.arrays["ao_raw"]
    reference = ssao_reference(result, box_corner_from(result.camera), radius)
    surface = facing(result, 0.2)
    assert np.abs(a - reference)[surface].mean() < 0.01
    size = a.shape[::-1]
    s = np.linspace(2.0, 0.08, 13)
    for line in (np.c_[s, 0 * s, s], np.c_[s, 0 * s, 0 * s + 2.0]):  # to the vertex, the edge
        pixels = pixels_of(result.camera, size, line)
        means, expected = tile_means(a, pixels), tile_means(reference, pixels)
        np.testing.assert_allclose(means, expected, atol=0.04)
        assert np.all(np.diff(means) > -0.01), means
        assert means[0] < 0.01 and means[-1] > 0.25
    vertex, edge = (tile_means(a, pixels_of(result.camera, size, [q]))[0]
                    for q in ((0.1, 0.0, 0.1), (0.1, 0.0, 2.0)))
    assert vertex > edge + 0.1


def test_inside_of_a_sphere_rises_with_the_radius(render):
    centre = (slice(116, 124), slice(156, 164))  # 8x8 pixels around the view axis
    means = []
    for radius in (1.0, 1.25, 1.5, 2.0, 2.5):  # beyond ~2.5 kernel points pass behind the eye
        result = render_ao(render, "sphere_inside.toml", "ssao", EXPORTS,
                           camera=WIDE_FROM_CENTRE, radius=radius, blur=False)
        a = result.arrays["ao_raw"]
        assert 0.0 <= a.min() and a.max() <= 1.0
        reference = ssao_reference(result, sphere_from_centre, radius)
        assert np.abs(a - reference).mean() < 0.01
        means.append(a[centre].mean())
    # The kernel is packed toward its centre: no point leaves the sphere before r = rho.
    assert means[0] < 0.01
    assert np.all(np.diff(means) > 0.02) and means[-1] > 0.3, means


def test_blurred_sphere_interior_is_smooth(render):
    # Seen from the centre, a sphere is the same in every direction: where the whole kernel is
    # in view A is one number, and the blur must not turn the 4x4 rotation tile into a pattern.
    radius = 1.5
    result = render_ao(render, "sphere_inside.toml", "ssao", EXPORTS, camera=WIDE_FROM_CENTRE,
                       radius=radius, blur=True)
    reach = radius * np.linalg.norm(hemisphere_kernel(16), axis=1).max()
    interior = frustum_margin(WIDE_FROM_CENTRE, result.image.shape[1::-1]) > reach
    assert interior.sum() > 1000
    ao = result.arrays["ao"][interior]
    assert ao.mean() > 0.1
    assert ao.std() < 0.02


def test_blur_removes_the_tile_pattern(render):
    # Inside a cylinder A changes with direction, so the 4x4 tile leaves a periodic pattern in
    # the raw A; its amplitude is the spread of the 16 tile-position means of A minus its local
    # 4x4 mean (which contains no period-4 component).
    result = render_ao(render, "cylinder_inside.toml", "ssao", EXPORTS, radius=3.0, blur=True)

    def tile_pattern(a):
        t = NOISE_TILE
        h, w = (s - s % t for s in a.shape)
        blocks = a[:h, :w].reshape(h // t, t, w // t, t)
        local = blocks.mean(axis=(1, 3), keepdims=True)
        return np.ptp((blocks - local).mean(axis=(0, 2)))

    raw, blurred = tile_pattern(result.arrays["ao_raw"]), tile_pattern(result.arrays["ao"])
    assert raw > 0.05
    assert blurred < 0.005


def test_sample_count_variants_are_cached(render, offscreen):
    shaders = offscreen.rc.shaders
    first = render_ao(render, "box_corner.toml", "ssao", radius=1.5, samples=16)
    count = shaders.cached
    render_ao(render, "box_corner.toml", "ssao", radius=1.5, samples=16)
    assert shaders.cached == count  # the same variant is reused frame after frame
    other = render_ao(render, "box_corner.toml", "ssao", radius=1.5, samples=64)
    assert shaders.cached == count + 1
    again = render_ao(render, "box_corner.toml", "ssao", radius=1.5, samples=16)
    assert shaders.cached == count + 1
    np.testing.assert_array_equal(again.arrays["ao_raw"], first.arrays["ao_raw"])
    assert np.abs(other.arrays["ao_raw"] - first.arrays["ao_raw"]).max() > 0.1


def test_kernel_is_a_packed_hemisphere():
    kernel = hemisphere_kernel(64)
    lengths = np.linalg.norm(kernel, axis=1)
    assert np.all(kernel[:, 2] >= 0) and lengths.max() <= 1.0
    # lerp(0.1, 1, (i/n)^2) packs points toward the centre: the first half is much shorter.
    assert lengths[:32].mean() < 0.5 * lengths[32:].mean()
    np.testing.assert_array_equal(kernel, hemisphere_kernel(64))  # reproducible


def test_noise_tile_is_centred_and_covers_the_circle():
    tile = rotation_tile(NOISE_SEED).reshape(-1, 4)
    np.testing.assert_allclose(np.hypot(tile[:, 0], tile[:, 1]), 1.0, atol=1e-6)
    assert np.abs(tile[:, :2].mean(axis=0)).max() < 0.05
    # one angle and one jitter in each sixteenth of [0, 1)
    assert sorted(np.floor(tile[:, 2] * 16).astype(int)) == list(range(16))
    assert sorted(np.floor(tile[:, 3] * 16).astype(int)) == list(range(16))


def test_every_parameter_reaches_scene_files_and_set(tmp_path):
    check_params_reach("ssao", tmp_path)
