"""The pixel-scale curvature estimators and curvature AO on the analytic scenes (radius-1
shapes, benchmarks/make_analytic_scenes.py), against their closed forms, in every pipeline: the
screen-space estimator (``fused``, ``two_pass``) and the G-buffer's own derivatives
(``gbuffer``). Every render here says ``scale = pixel`` (tests/test_radius_curvature.py tests
the radius scales)."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from ao_helpers import floating_sphere_scene
from paths import SCENES

from kurv.effects import default_config
from kurv.effects.quadric_model import NO_CURVATURE, exact_occlusion, horizon
from kurv.engine.params import Override
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.scene_file import SceneFile
from kurv.tools.cli import main

BORDER = 8  # pixels left out at the frame border
RHO = 1.0  # radius of the analytic shapes, world units
PIPELINES = ("fused", "two_pass", "gbuffer")
ESTIMATORS = ("fused", "gbuffer")  # one pipeline per estimator (two_pass is fused's twin)


def _render(render, scene, *settings, camera=None, size=None):
    overrides = [Override.parse(s) for s in ("curvature_ao.scale=pixel", *settings)]
    kwargs = {"camera": camera} if camera else {}
    if size:
        kwargs["size"] = size
    result = render(SceneFile.load(SCENES / scene, default_config()),
                    exports=("curvature", "ao_raw", "depth"), effect="curvature_ao",
                    overrides=overrides, **kwargs)
    inner = (slice(BORDER, -BORDER), slice(BORDER, -BORDER))
    return {name: array[inner] for name, array in result.arrays.items()}


def _fraction_within(values, expected, tolerance):
    return np.mean(np.abs(values - expected) <= tolerance)


@pytest.mark.parametrize("pipeline", PIPELINES)
@pytest.mark.parametrize("radius", [0.5, 1.0])
def test_inside_of_a_sphere(render, pipeline, radius):
    out = _render(render, "sphere_inside.toml", f"curvature_ao.pipeline={pipeline}",
                  f"curvature_ao.radius={radius}")
    k = out["curvature"]
    assert _fraction_within(k[..., 0], 1 / RHO, 0.03 / RHO) >= 0.95
    assert _fraction_within(k[..., 1], 1 / RHO, 0.03 / RHO) >= 0.95
    expected = horizon(radius / RHO) ** 2  # 0.1716 at r = ρ (the sphere's true AO is 0.25)
    assert _fraction_within(out["ao_raw"], expected, 0.01) >= 0.95


def test_inside_of_a_sphere_in_paper_mode(render):
    # Umbilic points: the isotropic form agrees with the exact one.
    out = _render(render, "sphere_inside.toml", "curvature_ao.mode=paper", "curvature_ao.radius=1")
    assert _fraction_within(out["ao_raw"], horizon(1.0) ** 2, 0.01) >= 0.95


@pytest.mark.parametrize("pipeline", PIPELINES)
@pytest.mark.parametrize("mode", ["exact", "paper"])
def test_sphere_seen_from_outside(render, pipeline, mode):
    out = _render(render, "sphere_outside.toml", f"curvature_ao.mode={mode}",
                  f"curvature_ao.pipeline={pipeline}", "curvature_ao.radius=1")
    on_sphere = out["depth"] > 0
    assert on_sphere.sum() > 5000
    k = out["curvature"][on_sphere]
    assert _fraction_within(k[:, 0], -1 / RHO, 0.03 / RHO) >= 0.95
    assert _fraction_within(k[:, 1], -1 / RHO, 0.03 / RHO) >= 0.95
    assert out["ao_raw"].max() < 0.005
    assert not out["curvature"][~on_sphere].any() and not out["ao_raw"][~on_sphere].any()


@pytest.mark.parametrize("pipeline", ESTIMATORS)
def test_curvature_does_not_depend_on_the_camera_distance(render, pipeline):
    for distance in (2.5, 8.0):
        camera = Camera(eye=(0.0, 0.0, distance), near=0.5, far=20.0)
        out = _render(render, "sphere_outside.toml", f"curvature_ao.pipeline={pipeline}",
                      camera=camera)
        k = out["curvature"][out["depth"] > 0]
        assert _fraction_within(k, -1 / RHO, 0.03 / RHO) >= 0.95


@pytest.mark.parametrize("pipeline", PIPELINES)
def test_inside_of_a_cylinder(render, pipeline):
    out = _render(render, "cylinder_inside.toml", f"curvature_ao.pipeline={pipeline}",
                  "curvature_ao.radius=1")
    k = out["curvature"]
    assert _fraction_within(k[..., 0], 1 / RHO, 0.03 / RHO) >= 0.95
    assert np.mean(np.abs(k[..., 1]) < 0.02 / RHO) >= 0.95
    # The cylinder occludes around its axis only: (1/2π) ∫ c*(r cos²φ / ρ)² dφ.
    assert _fraction_within(out["ao_raw"], exact_occlusion(1 / RHO, 0.0, 1.0), 0.01) >= 0.95


@pytest.mark.parametrize("pipeline", PIPELINES)
def test_plane(render, pipeline):
    distance = 2.0
    out = _render(render, "plane.toml", f"curvature_ao.pipeline={pipeline}",
                  "curvature_ao.radius=5", "curvature_ao.curvature_scale=10")
    assert np.abs(out["curvature"]).max() < 1e-3 / distance
    assert not out["ao_raw"].any()


def test_fused_and_two_pass_give_the_same_occlusion(render):
    fused, two_pass = (
        render("default.toml", exports=("ao_raw",), size=(160, 120), effect="curvature_ao",
               overrides=[Override.parse("curvature_ao.scale=pixel"),
                          Override.parse(f"curvature_ao.pipeline={p}")]).arrays["ao_raw"]
        for p in ("fused", "two_pass"))
    assert fused.max() > 0.3
    np.testing.assert_array_equal(fused, two_pass)


def test_sign_convention_is_the_opposite_of_trimesh(render):
    """trimesh (like libigl and Rusinkiewicz) calls a convex sphere's mean curvature positive;
    kurv calls it negative (concave = occluding = positive). trimesh's discrete mean curvature
    is half the sum of edge length x dihedral angle, signed + on convex edges, per unit area."""
    mesh = trimesh.load(SCENES / "assets/analytic/sphere_outside.glb", force="mesh")
    edges = mesh.vertices[mesh.face_adjacency_edges]
    lengths = np.linalg.norm(edges[:, 0] - edges[:, 1], axis=1)
    signs = np.where(mesh.face_adjacency_convex, 1.0, -1.0)
    trimesh_mean = 0.5 * np.sum(lengths * mesh.face_adjacency_angles * signs) / mesh.area
    out = _render(render, "sphere_outside.toml")
    kurv_mean = np.median(out["curvature"][out["depth"] > 0].mean(axis=-1))
    assert trimesh_mean > 0 > kurv_mean
    np.testing.assert_allclose(trimesh_mean, -kurv_mean, rtol=0.01)


@pytest.mark.parametrize("pipeline", ESTIMATORS)
def test_depth_discontinuities_stay_on_their_surface(render, tmp_path, pipeline):
    """A unit sphere floating in front of a plane: next to the silhouette the screen-space
    estimator takes the one-sided difference on the pixel's own surface, and the G-buffer's
    derivatives never leave the pixel's triangle, so neither side sees a false crease."""
    floating_sphere_scene(tmp_path)
    result = render(tmp_path / "step.toml", exports=("curvature", "ao_raw", "depth"),
                    effect="curvature_ao",
                    overrides=[Override.parse(s) for s in ("curvature_ao.radius=1",
                                                           "curvature_ao.scale=pixel",
                                                           f"curvature_ao.pipeline={pipeline}")])
    k, ao, depth = (result.arrays[n] for n in ("curvature", "ao_raw", "depth"))
    on_sphere = (depth > 0) & (depth < 4.5)
    on_plane = depth > 5.0
    known = k[..., 0] > NO_CURVATURE
    assert on_sphere.sum() > 5000 and on_plane.sum() > 5000
    assert np.mean(known[on_sphere | on_plane]) > 0.995
    assert _fraction_within(k[on_sphere & known], -1 / RHO, 0.03 / RHO) >= 0.99
    assert np.abs(k[on_plane & known]).max() < 1e-3
    assert ao.max() < 0.005  # the sphere does not occlude the plane: beyond the model


def test_kurv_render_exports_curvature_and_occlusion(tmp_path, capsys, gl_context):
    paths = {name: tmp_path / f"{name}.npy" for name in ("curvature", "ao_raw", "ao")}
    status = main(["render", str(SCENES / "sphere_inside.toml"), "-o", str(tmp_path / "s.png"),
                   "--size", "96x72", "--effect", "curvature_ao",
                   "--set", "curvature_ao.radius=1", "--set", "curvature_ao.scale=pixel",
                   *[arg for name, path in paths.items() for arg in ("--aov", f"{name}={path}")]])
    assert status == 0, capsys.readouterr().err
    k, raw, ao = (np.load(paths[name]) for name in ("curvature", "ao_raw", "ao"))
    assert k.shape == (72, 96, 2) and raw.shape == ao.shape == (72, 96)
    assert k.dtype == raw.dtype == np.float32
    inner = (slice(4, -4), slice(4, -4))
    np.testing.assert_allclose(k[inner], 1.0, atol=0.03)
    np.testing.assert_allclose(raw[inner], horizon(1.0) ** 2, atol=0.01)
    np.testing.assert_array_equal(ao, raw)  # blur off: ao is ao_raw
