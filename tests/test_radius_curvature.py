"""Curvature AO at the scale of the radius (``scale = radius | multi``) on the analytic scenes,
against their closed forms: the inside of a sphere and of a cylinder, a plane, a sphere from
outside, and the floor of a box corner (occlusion rising towards the crease)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ao_helpers import floating_sphere_scene
from paths import SCENES
from scipy import integrate

from kurv.effects import default_config
from kurv.effects.curvature_ao import MAX_OFFSET, azimuth_table
from kurv.engine.params import Override
from kurv.engine.reference.raytrace import RayScene, primary_hits
from kurv.engine.scene.loader import load_model
from kurv.engine.scene.scene_file import SceneFile

SCALES = ("radius", "multi")
PLACEMENTS = ("tangent", "screen")


def _ao(render, scene, *settings, size=(320, 240)):
    overrides = [Override.parse(s) for s in settings]
    result = render(SceneFile.load(SCENES / scene, default_config()), exports=("ao_raw",),
                    size=size, effect="curvature_ao", overrides=overrides)
    return result.arrays["ao_raw"].astype(np.float64), result.camera


def _inner(ao, size=(320, 240)):
    """Pixels whose samples all stay on screen (the clamp keeps them within MAX_OFFSET of the
    shorter side, plus a pixel)."""
    margin = int(MAX_OFFSET * min(size)) + 2
    return ao[margin:-margin, margin:-margin]


def cylinder_interior_occlusion(radius: float, rho: float = 1.0) -> float:
    """Cosine-weighted occlusion inside a cylinder of radius rho, exactly.

    From a point of the wall (normal z, axis along y), the ray of azimuth φ and sin(elevation)
    s meets the cylinder x² + (z − ρ)² = ρ² after t = 2ρ s / (cos²φ (1 − s²) + s²); it is
    blocked within r when s <= s*(φ) = r cos²φ / (ρ (1 + √(1 − (r/ρ)² sin²φ cos²φ))), and
    A = (1/2π) ∫ s*(φ)² dφ (each azimuth contributes ½ sin² h of the cosine-weighted total ½).
    """
    x = radius / rho

    def s_star(phi):
        c2, s2 = math.cos(phi) ** 2, math.sin(phi) ** 2
        return x * c2 / (1 + math.sqrt(max(1 - x * x * s2 * c2, 0.0)))

    value, _ = integrate.quad(lambda p: s_star(p) ** 2, 0, 2 * math.pi, epsabs=1e-12)
    return value / (2 * math.pi)


def test_the_cylinder_closed_form_agrees_with_the_reference_tables():
    # docs/quality.md: the ray-traced reference's mean A inside the cylinder (640x480, 256 spp)
    assert cylinder_interior_occlusion(0.5) == pytest.approx(0.0236, abs=2e-4)
    assert cylinder_interior_occlusion(1.0) == pytest.approx(0.0992, abs=3e-4)


def test_azimuths_interleave_between_scales():
    one, two = azimuth_table(1), azimuth_table(2)
    np.testing.assert_allclose(np.hypot(two[:, 0], two[:, 1]), 1, rtol=1e-6)
    angles = np.sort(np.mod(np.arctan2(two[:, 1], two[:, 0]), np.pi))
    np.testing.assert_allclose(np.diff(angles), np.pi / 8, atol=1e-6)  # 8 even half-turn steps
    np.testing.assert_allclose(one, two[:4])


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("placement", PLACEMENTS)
@pytest.mark.parametrize("radius", [0.5, 1.0])
def test_inside_of_a_sphere_is_exact(render, scale, placement, radius):
    # The circle through the point and any sample of the sphere is the sphere's great circle:
    # sin h = r / (2ρ) in every azimuth, A = (r / 2ρ)², the true occlusion (0.25 at r = ρ),
    # wherever the samples land.
    ao, _ = _ao(render, "sphere_inside.toml", f"curvature_ao.scale={scale}",
                f"curvature_ao.placement={placement}", f"curvature_ao.radius={radius}")
    inner = _inner(ao)
    exact = (radius / 2) ** 2
    assert abs(inner.mean() - exact) < 0.001
    assert np.mean(np.abs(inner - exact) <= 0.005) >= 0.99


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("radius, tolerance", [(0.5, 0.001), (1.0, 0.009)])
def test_inside_of_a_cylinder(render, scale, radius, tolerance):
    # Along the axis the samples stay on a straight line (κ = 0), across it on the circle of
    # radius ρ (exact); between them the cut is an ellipse, which the circle through a sample
    # nearer than r extrapolates a little low: 0.0005 at r = 0.5, 0.008 at r = 1, where the
    # clamp keeps the samples within a quarter of the image of the point (docs/curvature-ao.md).
    ao, _ = _ao(render, "cylinder_inside.toml", f"curvature_ao.scale={scale}",
                f"curvature_ao.radius={radius}")
    inner = _inner(ao)
    exact = cylinder_interior_occlusion(radius)
    assert abs(inner.mean() - exact) < tolerance
    assert inner.mean() <= exact + 0.001  # never more than the truth


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("placement", PLACEMENTS)
@pytest.mark.parametrize("normal", ["shading", "geometric"])
def test_plane_is_open(render, scale, placement, normal):
    ao, _ = _ao(render, "plane.toml", f"curvature_ao.scale={scale}",
                f"curvature_ao.placement={placement}", f"curvature_ao.normal={normal}",
                "curvature_ao.radius=1")
    assert ao.max() < 1e-4


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("placement", PLACEMENTS)
@pytest.mark.parametrize("mode", ["exact", "paper"])
def test_sphere_seen_from_outside_is_open(render, scale, placement, mode):
    # Convex: every sample lies below the tangent plane (only the occluding side counts), and
    # samples beyond the silhouette read the background.
    ao, _ = _ao(render, "sphere_outside.toml", f"curvature_ao.scale={scale}",
                f"curvature_ao.placement={placement}", f"curvature_ao.mode={mode}",
                "curvature_ao.radius=1")
    assert ao.max() < 1e-4


@pytest.mark.parametrize("scale", SCALES)
@pytest.mark.parametrize("placement", PLACEMENTS)
def test_box_corner_floor_darkens_towards_the_wall(render, scale, placement):
    # The floor y = 0 in front of the wall x = 0: flat faces, so the pixel scale sees nothing
    # but the crease line; at the radius scale the wall rises within reach of the samples, and
    # A grows towards the crease, 0 beyond the radius. Placed in the tangent plane the samples
    # reach exactly the radius along the floor: A is monotonic (a plateau at the wall) and 0
    # beyond r. Placed on the screen they reach r / cos θ along the floor seen at the slant θ:
    # A still rises towards the wall over the radius, with a dip of up to 0.01 in its last fifth
    # (samples high on the slanted wall pass the 2r cut-off) and up to 0.01 a little beyond r.
    radius = 1.0
    ao, camera = _ao(render, "box_corner.toml", f"curvature_ao.scale={scale}",
                     f"curvature_ao.placement={placement}", f"curvature_ao.radius={radius}")
    scene = SceneFile.load(SCENES / "box_corner.toml", default_config())
    hits = primary_hits(RayScene.from_scene(load_model(scene.model)), camera, (320, 240))
    x, z = hits.points[..., 0], hits.points[..., 2]
    floor = hits.mask & (hits.normals[..., 1] > 0.999) & (z > radius + 0.1) & (z < 4 - radius)
    edges = np.linspace(0.0, 1.5 * radius, 13)
    means = []
    for lo, hi in zip(edges, edges[1:], strict=False):
        band = floor & (x >= lo) & (x < hi)
        assert np.count_nonzero(band) > 50
        means.append(float(ao[band].mean()))
    means = np.array(means)
    assert means[0] > 0.1  # the crease occludes (the truth is 0.5 at the wall)
    beyond = floor & (x > radius + 0.1)
    if placement == "tangent":
        assert np.all(np.diff(means) <= 3e-3)  # monotonic towards the crease
        assert ao[beyond].max() < 1e-3  # nothing within reach beyond the radius
    else:
        assert np.all(np.diff(means[1:]) <= 3e-3)  # monotonic from a fifth of r outwards
        assert means[0] > means[1] - 0.01
        assert ao[beyond].max() < 0.01


def test_a_floating_sphere_casts_no_halo_on_the_plane_behind(render, tmp_path):
    # A unit sphere 1 unit in front of a plane, radius 1: nothing on the plane is within the
    # radius of the sphere but the one point under its pole (the reference is 0 there too).
    # Samples from plane pixels next to the silhouette land on the sphere 2 or more units away,
    # beyond the cut-off, so they do not count.
    floating_sphere_scene(tmp_path)
    for scale in SCALES:
        result = render(tmp_path / "step.toml", exports=("ao_raw",), effect="curvature_ao",
                        overrides=[Override.parse("curvature_ao.radius=1"),
                                   Override.parse(f"curvature_ao.scale={scale}")])
        assert result.arrays["ao_raw"].max() < 1e-3
