"""The ray-traced reference AO against closed forms, the rasteriser's pixel grid, and its cache.

Standard errors: the reference averages `spp` binary ray results, so a pixel's estimate of an
occlusion A has the standard error SE = sqrt(A (1 - A) / spp) of independent samples. Its
stratified (Sobol') samples do better; the tests hold every pixel to 3 SE and check that the
sampler really is better than independent samples.
"""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from paths import SCENES

from kurv.effects import default_config
from kurv.engine.reference.hemisphere import hemisphere_directions, sobol_net
from kurv.engine.reference.raytrace import (
    RayScene,
    SurfaceHits,
    camera_rays,
    primary_hits,
    surface_offsets,
)
from kurv.engine.reference.reference_ao import (
    ReferenceSettings,
    compute_reference,
    trace_occlusion,
)
from kurv.engine.reference.reference_cache import ReferenceCache
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.loader import load_model
from kurv.engine.scene.scene_file import SceneFile


@cache
def _scene(name: str):
    scene_file = SceneFile.load(SCENES / name, default_config())
    return scene_file, load_model(scene_file.model)


def _reference(name, size, radius, spp=64, weighting="cosine", camera=None, **kwargs):
    scene_file, model = _scene(name)
    camera = camera or scene_file.resolve_camera(model, size[0] / size[1])
    settings = ReferenceSettings(radius, spp, weighting)
    return compute_reference(model, camera, size, settings, workers=kwargs.pop("workers", 1),
                             **kwargs)


def _standard_error(exact, spp):
    return np.sqrt(exact * (1 - exact) / spp)


@pytest.mark.parametrize("weighting", ["cosine", "uniform"])
@pytest.mark.parametrize("radius", [0.5, 1.0])
def test_inside_of_a_sphere_matches_the_chord_formula(weighting, radius):
    # From a point on the inside of a sphere of radius rho, a ray at angle theta to the normal
    # travels the chord 2 rho cos(theta) before it leaves, so it is blocked within r exactly when
    # cos(theta) <= r / (2 rho). Uniform rays have cos(theta) uniform on [0, 1]: A_u = r/(2 rho).
    # Cosine-weighted rays have cos^2(theta) uniform: A_c = (r / (2 rho))^2. Here rho = 1.
    spp = 64
    exact = radius / 2 if weighting == "uniform" else (radius / 2) ** 2
    ref = _reference("sphere_inside.toml", (64, 48), radius, spp, weighting)
    assert ref.hits.mask.all()  # the camera sits at the centre: every pixel sees the sphere
    error = ref.ao - exact
    se = _standard_error(exact, spp)
    assert np.abs(error).max() <= 3 * se
    # Unbiased: the mean over the 3072 independent pixels is within 3 standard errors of the
    # mean. The 20480 facets are no measurable error at this level (about 1e-4 at 256 spp).
    assert abs(error.mean()) <= 3 * se / np.sqrt(error.size)
    # Stratified: the error is well below that of independent samples.
    assert np.sqrt(np.mean(error**2)) < se / 3


def test_a_plane_is_open():
    ref = _reference("plane.toml", (64, 48), radius=1.0, spp=32)
    assert ref.hits.mask.all() and not ref.ao.any()


def test_a_plane_at_a_grazing_angle_does_not_occlude_itself():
    # Seen at up to 86 degrees from its normal, far from the origin: the offset of the ray
    # origins must keep float32 rounding from hitting the plane's own triangles.
    camera = Camera(eye=(0.0, -3.9, 0.25), target=(0.0, 3.0, 0.0), near=0.05, far=20.0)
    ref = _reference("plane.toml", (64, 48), radius=2.0, spp=32, camera=camera)
    assert ref.hits.mask.sum() > 1000 and not ref.ao.any()


def test_primary_rays_pass_through_pixel_centres_with_a_deep_frustum():
    # far / near = 1e5, eye far from the origin, a tilted up vector and a wide aspect: each ray,
    # projected with the camera's float64 projection x view, lands on its pixel centre at the
    # near plane, half way and at the far plane, to 1e-4 px. (The float32 inverse of
    # projection x view that the rays were unprojected with before missed by 0.009 px on
    # Sponza's far / near of 17,000.)
    camera = Camera(eye=(120.0, 35.0, -80.0), target=(3.0, -2.0, 7.0), up=(0.1, 1.0, 0.2),
                    fov=60.0, near=0.01, far=1000.0)
    w, h = size = (64, 36)
    origins, directions, lengths = camera_rays(camera, size)
    matrix = camera.projection64(w / h) @ camera.view_matrix64()
    centres = np.stack(np.meshgrid(np.arange(w) + 0.5, np.arange(h) + 0.5), axis=-1)
    for fraction in (0.0, 0.5, 1.0):
        points = origins + directions * (fraction * lengths)[..., None]
        clip = np.concatenate([points, np.ones((h, w, 1))], axis=-1) @ matrix.T
        ndc = clip[..., :3] / clip[..., 3:]
        pixels = np.stack([(ndc[..., 0] + 1) / 2 * w, (1 - ndc[..., 1]) / 2 * h], axis=-1)
        assert np.abs(pixels - centres).max() < 1e-4
    # From the near plane to the far plane: view depth near at the start, far at the end.
    view = camera.view_matrix64()
    ends = np.stack([origins, origins + directions * lengths[..., None]])
    depth = -(ends @ view[:3, :3].T + view[:3, 3])[..., 2]
    np.testing.assert_allclose(depth[0], camera.near, rtol=1e-9)
    np.testing.assert_allclose(depth[1], camera.far, rtol=1e-9)
    # The float64 matrices are glm's (what the rasteriser uses) to float32 precision.
    np.testing.assert_allclose(camera.view_matrix64(), np.array(camera.view_matrix()),
                               atol=1e-5 * 150)
    np.testing.assert_allclose(camera.projection64(w / h), np.array(camera.projection(w / h)),
                               rtol=1e-6, atol=1e-9)


def _quad(centre, normal, half):
    """Two triangles: a square of half-width `half` around `centre`, facing `normal`."""
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    t = np.cross(n, [0.3, 0.5, 0.8])
    t /= np.linalg.norm(t)
    b = np.cross(n, t)
    c = np.asarray(centre, float)
    corners = [c - half * t - half * b, c + half * t - half * b, c + half * t + half * b,
               c - half * t + half * b]
    return np.array(corners), np.array([[0, 1, 2], [0, 2, 3]]), n


@pytest.mark.parametrize("scale", [1.0, 50.0, 5000.0])
def test_tilted_planes_far_from_the_origin_do_not_occlude_themselves(scale):
    # A plane in general position (no coordinate zero, so every one is rounded), 10 to 1000
    # of its sizes away from the origin, seen at 86 degrees from its normal: no ray may re-hit
    # the triangle it starts on.
    rng = np.random.default_rng(int(scale))
    for _ in range(3):
        centre = rng.normal(size=3) * scale * 20
        vertices, faces, n = _quad(centre, rng.normal(size=3), scale)
        scene = RayScene(vertices, faces)
        along = np.cross(n, [1.0, 0.0, 0.0])
        along /= np.linalg.norm(along)
        eye = centre + 0.6 * scale * (n * np.cos(np.radians(86)) + along * np.sin(np.radians(86)))
        camera = Camera(eye=tuple(eye), target=tuple(centre), up=tuple(n), fov=60.0,
                        near=scale * 1e-3, far=scale * 10)
        hits = primary_hits(scene, camera, (64, 48))
        ao = trace_occlusion(scene, hits, ReferenceSettings(scale / 2, 64), workers=1)
        assert hits.mask.sum() > 1000 and not ao.any()


def test_a_gap_narrower_than_the_old_ray_offset_is_seen():
    # A floor y = 0 under a ceiling y = g, 10 units wide: a ray from the floor at angle theta to
    # the normal reaches the ceiling after g / cos(theta), so within r when cos(theta) >= g / r;
    # cosine-weighted rays have cos^2(theta) uniform: A_c = 1 - (g / r)^2. Rays start an offset
    # e above the floor, which narrows the gap: A_c = 1 - ((g - e) / r)^2. Here g = 5e-5 is half
    # the 1e-5 of the scene's extent that rays used to start at (the ceiling was then below the
    # ray origins and A was 0); the offset now is a few float32 ulps of the coordinates (about
    # 4e-6 at 5 units).
    g, r = 5e-5, 1e-4
    floor, floor_faces, _ = _quad((0, 0, 0), (0, 1, 0), 5.0)
    ceiling, ceiling_faces, _ = _quad((0, g, 0), (0, -1, 0), 5.0)
    scene = RayScene(np.concatenate([floor, ceiling]),
                     np.concatenate([floor_faces, ceiling_faces + 4]))
    rng = np.random.default_rng(2)
    n = 2000
    points = np.zeros((n, 3))
    points[:, [0, 2]] = rng.uniform(-3, 3, size=(n, 2))
    points[:, 1] = 0.0
    # Which floor triangle each point is on: the one whose corners' barycentric weights are >= 0.
    tri = np.zeros(n, dtype=np.int64)
    v = floor[floor_faces[1]]
    e1, e2, d = v[1] - v[0], v[2] - v[0], points - v[0]
    m = np.array([[e1 @ e1, e1 @ e2], [e1 @ e2, e2 @ e2]])
    uv = np.linalg.solve(m, np.stack([d @ e1, d @ e2]))
    tri[(uv >= 0).all(axis=0) & (uv.sum(axis=0) <= 1)] = 1
    hits = SurfaceHits(mask=np.ones((1, n), bool), points=points[None],
                       normals=np.tile([0.0, 1.0, 0.0], (1, n, 1)),
                       depth=np.ones((1, n)), triangles=tri[None])
    spp = 64
    offsets = surface_offsets(scene, points, tri)
    assert offsets.max() < 1e-5
    exact = 1 - ((g - offsets) / r) ** 2
    ao = trace_occlusion(scene, hits, ReferenceSettings(r, spp), workers=1)[0]
    se = _standard_error(exact, spp)
    assert np.all(np.abs(ao - exact) <= 3 * se)
    assert abs((ao - exact).mean()) <= 3 * se.mean() / np.sqrt(n)


@pytest.mark.parametrize("weighting", ["cosine", "uniform"])
def test_box_corner_matches_a_half_space_wall(weighting):
    # A floor point at distance d from a wall perpendicular to the floor, the wall extending
    # beyond the radius r, seen along a ray at angle theta to the floor's normal and azimuth psi
    # from the direction towards the wall: the ray reaches the wall's plane after
    # t = d / (sin(theta) cos(psi)), so it is blocked within r when sin(theta) cos(psi) >= d / r.
    # * Cosine weighting: (sin(theta) cos(psi), sin(theta) sin(psi)) is uniform on the unit disk
    #   (Malley's method), so A_c is the area of the disk's segment x >= a = d / r over pi:
    #   A_c = (acos(a) - a sqrt(1 - a^2)) / pi.
    # * Uniform weighting: the directions with x >= a form a cap of solid angle 2 pi (1 - a) on
    #   the sphere, half of it above the floor: A_u = pi (1 - a) / (2 pi) = (1 - a) / 2.
    # Both are 0 for d >= r and 1/2 at the wall. Points closer than r to the other wall (z = 0)
    # or to the wall's far edge (z = 4) are left out.
    radius, spp = 1.0, 64
    camera = Camera(eye=(1.8, 1.6, 2.0), target=(0.4, 0.0, 2.0), fov=60.0, near=0.1, far=20.0)
    ref = _reference("box_corner.toml", (96, 72), radius, spp, weighting, camera=camera)
    points, normals = ref.hits.points, ref.hits.normals
    z = points[..., 2]
    floor = ref.hits.mask & (normals[..., 1] > 0.999) & (z > radius + 0.02) & (z < 4 - radius)
    a = np.clip(points[..., 0][floor] / radius, 0, 1)
    if weighting == "cosine":
        exact = (np.arccos(a) - a * np.sqrt(1 - a * a)) / np.pi
    else:
        exact = (1 - a) / 2
    assert np.count_nonzero(a < 0.9) > 1000  # enough pixels close to the wall
    error = np.abs(ref.ao[floor] - exact)
    assert np.all(error <= 3 * _standard_error(exact, spp) + 1e-7)


def test_reference_follows_the_rasteriser_pixel_grid(render):
    # Depth and geometric normals of the primary rays against the G-buffer, on a scene that is
    # not symmetric top to bottom: a flipped row order or another camera would show at once.
    size = (128, 96)
    result = render("box_corner.toml", exports=("depth", "normal"), size=size)
    _, model = _scene("box_corner.toml")
    hits = primary_hits(RayScene.from_scene(model), result.camera, size)
    depth = result.arrays["depth"]
    covered = depth > 0
    assert covered.sum() > 3000
    assert np.count_nonzero(covered != hits.mask) <= 0.01 * covered.sum()  # silhouette pixels
    both = covered & hits.mask
    np.testing.assert_allclose(hits.depth[both], depth[both], rtol=1e-3)
    view = np.array(result.camera.view_matrix())[:3, :3]
    normals = hits.normals @ view.T  # to view space, as the G-buffer stores them
    agree = np.linalg.norm(normals - result.arrays["normal"], axis=-1) < 3e-3
    assert np.count_nonzero(both & ~agree) <= 0.002 * both.sum()  # pixels on the creases


def test_hemisphere_directions_have_the_right_distribution():
    # Over the hemisphere, E[cos theta] is 2/3 for cosine-weighted and 1/2 for uniform rays.
    rng = np.random.default_rng(1)
    normals = rng.normal(size=(500, 3))
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    net = sobol_net(64)
    for weighting, mean_cos in (("cosine", 2 / 3), ("uniform", 1 / 2)):
        d = hemisphere_directions(normals, np.arange(500), net, weighting)
        np.testing.assert_allclose(np.linalg.norm(d, axis=-1), 1, atol=1e-5)
        cos = np.einsum("nsj,nj->ns", d, normals)
        assert cos.min() > 0
        assert abs(cos.mean() - mean_cos) < 2e-3


def test_workers_do_not_change_the_result(monkeypatch):
    import kurv.engine.reference.reference_ao as reference_ao

    monkeypatch.setattr(reference_ao, "RAYS_PER_CHUNK", 4096)  # many chunks of 256 pixels
    one = _reference("box_corner.toml", (48, 36), 1.0, spp=16, workers=1)
    two = _reference("box_corner.toml", (48, 36), 1.0, spp=16, workers=2)
    assert one.ao.any()
    np.testing.assert_array_equal(one.ao, two.ao)


def test_cache_reuses_identical_calls_and_recomputes_on_change(tmp_path, monkeypatch):
    import kurv.engine.reference.reference_ao as reference_ao

    store = ReferenceCache(tmp_path)
    traced = []
    original = reference_ao.trace_occlusion
    monkeypatch.setattr(reference_ao, "trace_occlusion",
                        lambda *a, **k: traced.append(1) or original(*a, **k))
    first = _reference("box_corner.toml", (48, 36), 1.0, spp=16, cache=store)
    again = _reference("box_corner.toml", (48, 36), 1.0, spp=16, cache=store)
    assert len(traced) == 1 and not first.cached and again.cached
    np.testing.assert_array_equal(first.ao, again.ao)
    np.testing.assert_array_equal(first.hits.points, again.hits.points)
    wider = _reference("box_corner.toml", (48, 36), 1.5, spp=16, cache=store)
    assert len(traced) == 2 and not wider.cached and wider.ao.mean() > first.ao.mean()
    for change in ({"spp": 32}, {"weighting": "uniform"}, {"size": (50, 36)}):
        args = {"size": (48, 36), "spp": 16, **change}
        _reference("box_corner.toml", args.pop("size"), 1.0, cache=store, **args)
    assert len(traced) == 5
    assert len(list(tmp_path.glob("*.npz"))) == 5


def test_cache_key_depends_on_geometry_and_camera():
    camera = Camera()
    key = ReferenceCache.key(b"triangles", camera, (8, 8), radius=1.0)
    assert key == ReferenceCache.key(b"triangles", Camera(), (8, 8), radius=1.0)
    assert key != ReferenceCache.key(b"triangleZ", camera, (8, 8), radius=1.0)
    assert key != ReferenceCache.key(b"triangles", Camera(fov=46.0), (8, 8), radius=1.0)


def test_unreadable_cache_files_are_recomputed(tmp_path):
    store = ReferenceCache(tmp_path)
    first = _reference("plane.toml", (16, 12), 0.5, spp=4, cache=store)
    (path,) = tmp_path.glob("*.npz")
    path.write_bytes(b"truncated")
    again = _reference("plane.toml", (16, 12), 0.5, spp=4, cache=store)
    assert not first.cached and not again.cached
