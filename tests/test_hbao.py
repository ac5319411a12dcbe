"""HBAO (effects/hbao.py) on the analytic scenes, against the horizon integral's closed forms.

Seen from its centre, the inside of a sphere of radius ρ has its normal along every view ray
and its horizon at the chord of length r: sin h = r / (2ρ) in every direction, so the horizon
integral is exact there: A = r / (2ρ) without attenuation, and with W(d) = 1 - d²/R² the
per-sample sum tends to ∫ W dh = r / (3ρ).
"""

from __future__ import annotations

import numpy as np
import pytest
from ao_helpers import (
    WIDE_FROM_CENTRE,
    check_params_reach,
    frustum_margin,
    pixels_of,
    render_ao,
    tile_means,
)

from kurv.effects import registry
from kurv.engine.params import from_dict

EXPORTS = ("ao_raw", "ao", "depth", "normal")


def _ball_in_view(radius):
    # Pixels whose whole ball of influence is on the screen (seen from the sphere's centre it
    # subtends asin(r / rho)); elsewhere directions leave the screen before the horizon.
    return frustum_margin(WIDE_FROM_CENTRE, (320, 240)) > radius


@pytest.mark.parametrize("radius", [0.25, 0.5])
def test_inside_of_a_sphere_is_the_uniform_occlusion(render, radius):
    exact = radius / 2  # r / (2 rho) with rho = 1
    inside = _ball_in_view(radius)
    result = render_ao(render, "sphere_inside.toml", "hbao", EXPORTS, camera=WIDE_FROM_CENTRE,
                       radius=radius, attenuation=False, bias=0.0, blur=True)
    raw, ao = result.arrays["ao_raw"][inside], result.arrays["ao"][inside]
    assert inside.sum() > 5000
    # 8 directions x 4 steps: the last sample below r is on average a tenth of r short of it.
    assert abs(raw.mean() - exact) < 0.03
    assert np.abs(ao - exact).max() < 0.03
    fine = render_ao(render, "sphere_inside.toml", "hbao", EXPORTS, camera=WIDE_FROM_CENTRE,
                     radius=radius, attenuation=False, bias=0.0, blur=False, steps=16)
    assert np.abs(fine.arrays["ao_raw"][inside] - exact).max() < 0.015


@pytest.mark.parametrize("radius", [0.25, 0.5])
def test_attenuated_inside_of_a_sphere(render, radius):
    inside = _ball_in_view(radius)
    result = render_ao(render, "sphere_inside.toml", "hbao", EXPORTS, camera=WIDE_FROM_CENTRE,
                       radius=radius, bias=0.0, blur=False, steps=32)
    np.testing.assert_allclose(result.arrays["ao_raw"][inside], radius / 3, atol=0.01)


def test_bias_angle_lowers_the_occlusion(render):
    # With the tangent raised by the bias angle b, the sphere interior gives
    # sin h - sin b where the horizon is above it (attenuation off).
    radius, bias = 0.5, 5.0
    inside = _ball_in_view(radius)
    plain, biased = (render_ao(render, "sphere_inside.toml", "hbao", EXPORTS,
                               camera=WIDE_FROM_CENTRE, radius=radius, attenuation=False,
                               blur=False, steps=16, bias=b).arrays["ao_raw"][inside]
                     for b in (0.0, bias))
    np.testing.assert_allclose(plain - biased, np.sin(np.radians(bias)), atol=0.005)


def test_box_corner_grows_toward_edge_and_vertex(render):
    result = render_ao(render, "box_corner.toml", "hbao", EXPORTS, radius=1.0, blur=False)
    a = result.arrays["ao_raw"]
    size = a.shape[::-1]
    s = np.linspace(2.0, 0.08, 13)
    for line in (np.c_[s, 0 * s, s], np.c_[s, 0 * s, 0 * s + 2.0]):  # to the vertex, the edge
        means = tile_means(a, pixels_of(result.camera, size, line))
        assert np.all(np.diff(means) > -0.01), means
        assert means[0] < 0.01 and means[-1] > 0.25
    vertex, edge = (tile_means(a, pixels_of(result.camera, size, [q]))[0]
                    for q in ((0.1, 0.0, 0.1), (0.1, 0.0, 2.0)))
    assert vertex > edge + 0.1


def uniform_occlusion_of_box_corner(x, z, radius, n=200_000):
    """Fraction of the floor's hemisphere whose rays meet a wall x = 0 or z = 0 within `radius`.

    From the floor point (x, 0, z), a direction w meets the wall x = 0 within r when
    w_x < -x / r (and z = 0 when w_z < -z / r); a Fibonacci lattice of n uniform directions
    integrates that.
    """
    i = np.arange(n) + 0.5
    up = i / n  # uniform in [0, 1): uniform directions on the hemisphere
    phi = i * np.pi * (3 - np.sqrt(5))
    across = np.sqrt(1 - up**2)
    wx, wz = across * np.cos(phi), across * np.sin(phi)
    return np.array([np.mean((wx < -a / radius) | (wz < -b / radius))
                     for a, b in zip(x, z, strict=True)])


def test_box_corner_without_attenuation_is_the_uniform_occlusion(render):
    # The depth buffer of the corner is a height field, so below each horizon everything is
    # solid; HBAO counts a little more than the radius-limited occlusion, as the walls beyond r
    # under the horizon count too.
    radius = 1.0
    result = render_ao(render, "box_corner.toml", "hbao", EXPORTS, radius=radius,
                       attenuation=False, bias=0.0, blur=False)
    a = result.arrays["ao_raw"]
    c = np.linspace(0.8, 0.06, 8)
    for x, z in ((c, 0 * c + 2.0), (c, c)):  # toward the edge x = 0, toward the vertex
        measured = tile_means(a, pixels_of(result.camera, a.shape[::-1], np.c_[x, 0 * c, z]))
        expected = uniform_occlusion_of_box_corner(x, z, radius)
        np.testing.assert_allclose(measured, expected, atol=0.05)
    # the closed forms at the foot of one wall and in the corner: 1/2 and 3/4
    np.testing.assert_allclose(uniform_occlusion_of_box_corner([0.0, 0.0], [2.0, 0.0], radius),
                               [0.5, 0.75], atol=1e-3)


def test_direction_and_step_variants_are_cached(render, offscreen):
    shaders = offscreen.rc.shaders
    first = render_ao(render, "box_corner.toml", "hbao", directions=8, steps=4)
    count = shaders.cached
    render_ao(render, "box_corner.toml", "hbao", directions=8, steps=4)
    assert shaders.cached == count
    render_ao(render, "box_corner.toml", "hbao", directions=4, steps=4)
    render_ao(render, "box_corner.toml", "hbao", directions=8, steps=8)
    assert shaders.cached == count + 2
    again = render_ao(render, "box_corner.toml", "hbao", directions=8, steps=4)
    assert shaders.cached == count + 2
    np.testing.assert_array_equal(again.arrays["ao_raw"], first.arrays["ao_raw"])


def test_presets_are_valid_and_tap_matched():
    cls = registry()["hbao"]
    assert set(cls.presets) == {"8x4", "4x4"}
    for name, values in cls.presets.items():
        params = from_dict(cls.Params, values)
        assert f"{params.directions}x{params.steps}" == name
    assert cls.Params().directions * cls.Params().steps == 32  # the default is 8x4
    assert from_dict(cls.Params, cls.presets["4x4"]).directions * 4 == 16  # SSAO-16's taps


def test_every_parameter_reaches_scene_files_and_set(tmp_path):
    check_params_reach("hbao", tmp_path)
