"""The quadric model of curvature AO in numpy (effects/quadric_model.py), against closed forms, the
integral by adaptive quadrature and a brute-force ray cast. No GL: these pin the reference that
the shader tests compare with."""

from __future__ import annotations

import numpy as np
import pytest

from kurv.effects.quadric_model import (
    NO_CURVATURE,
    exact_occlusion,
    horizon,
    integrated_occlusion,
    occlusion,
    paper_occlusion,
    raycast_occlusion,
    sphere_interior_occlusion,
)

# (k_max, k_min, radius): concave, umbilic, cylinder-like, saddles (mild to strong), convex.
CASES = [
    (1.0, 1.0, 1.0), (2.0, 0.5, 0.7), (10.0, 10.0, 0.2), (1.0, 0.0, 1.0), (4.0, 0.0, 1.0),
    (8.0, -2.0, 1.0), (4.0, -4.0, 1.0), (1.0, -8.0, 1.0), (16.0, -1.0, 0.5), (3.0, 1.0, 2.0),
    (-1.0, -1.0, 1.0), (0.0, -3.0, 1.0),
]


def test_horizon_is_the_parabola_sphere_intersection():
    # The parabola z = x ρ² / 2 (x = rκ, r = 1) meets the unit circle at sin(elevation) = c*.
    for x in (0.01, 0.5, 1.0, 3.0, 40.0):
        c = horizon(x)
        rho = np.sqrt(1.0 - c * c)
        assert x * rho**2 / 2 == pytest.approx(c, rel=1e-12)
    assert horizon(1.0) == pytest.approx(np.sqrt(2.0) - 1.0)
    assert horizon(1e-9) == pytest.approx(5e-10)  # x/2 for small x, no cancellation
    assert horizon(0.0) == 0.0 and horizon(-2.0) == 0.0


def test_umbilic_points_are_c_star_squared_in_both_modes():
    for k, r in ((1.0, 1.0), (1.0, 0.5), (3.0, 0.2), (0.5, 4.0)):
        expected = horizon(r * k) ** 2
        assert exact_occlusion(k, k, r) == pytest.approx(expected, abs=1e-12)
        assert paper_occlusion(k, k, r) == pytest.approx(expected, abs=1e-12)
    # The inside of a unit sphere at r = ρ: 0.1716 from the quadric, 0.25 in truth.
    assert exact_occlusion(1.0, 1.0, 1.0) == pytest.approx(0.17157, abs=1e-5)
    assert sphere_interior_occlusion(1.0, 1.0) == 0.25


@pytest.mark.parametrize("k_max, k_min, radius", CASES)
def test_exact_mode_matches_the_brute_force_ray_cast(k_max, k_min, radius):
    shader_rule = exact_occlusion(k_max, k_min, radius)
    assert shader_rule == pytest.approx(raycast_occlusion(k_max, k_min, radius), abs=0.002)


@pytest.mark.parametrize(("quadrature", "bound", "tolerance"),
                         [(4, 5.0, 1e-3), (4, 10.0, 4e-3), (8, 20.0, 5e-4), (16, 50.0, 1e-3)])
def test_quadrature_error_against_the_integral(quadrature, bound, tolerance):
    """The shader's Gauss–Chebyshev rule on the occluding arc, over every sign pattern of
    (r k_max, r k_min) up to `bound` (the accuracy table of docs/curvature-ao.md)."""
    ks = np.linspace(-bound, bound, 15)
    errors = [abs(exact_occlusion(a, b, 1.0, quadrature) - integrated_occlusion(a, b, 1.0))
              for a in ks for b in ks if a >= b]
    assert max(errors) < tolerance


def test_convex_and_unknown_points_are_open():
    k = np.array([-1.0, -0.1, 0.0, NO_CURVATURE])
    for mode in ("exact", "paper"):
        assert not occlusion(k, k, 1.0, mode=mode).any()
    assert exact_occlusion(0.0, -5.0, 2.0) == 0.0


def test_saddles_occlude_only_in_exact_mode():
    assert exact_occlusion(4.0, -4.0, 1.0) > 0.2
    assert paper_occlusion(4.0, -4.0, 1.0) == 0.0
    # Paper mode reads only the mean curvature; exact mode sees the anisotropy.
    assert paper_occlusion(2.0, 0.0, 1.0) == pytest.approx(paper_occlusion(1.0, 1.0, 1.0))


def test_small_radius_limit():
    """For small r k, c*(x) = x/2 - x³/8 + ..., so with both curvatures >= 0 the exact mode is
    r²(3k₁² + 2k₁k₂ + 3k₂²)/32 (the mean of κ(φ)² over φ) and paper mode r²(k₁ + k₂)²/16."""
    r = 1e-3
    for k1, k2 in ((2.0, 0.0), (3.0, 1.0), (1.0, 1.0)):
        exact = r * r * (3 * k1 * k1 + 2 * k1 * k2 + 3 * k2 * k2) / 32
        assert exact_occlusion(k1, k2, r) == pytest.approx(exact, rel=1e-5)
        assert paper_occlusion(k1, k2, r) == pytest.approx(r * r * (k1 + k2) ** 2 / 16, rel=1e-5)


def test_scale_and_radius_enter_only_through_their_product():
    k1, k2 = np.array([3.0, 1.0, 8.0, -1.0]), np.array([1.0, -2.0, 0.5, -3.0])
    for mode in ("exact", "paper"):
        doubled_scale = occlusion(k1, k2, 0.25, mode=mode, curvature_scale=2.0)
        doubled_radius = occlusion(k1, k2, 0.5, mode=mode)
        np.testing.assert_allclose(doubled_scale, doubled_radius, atol=1e-15)
        assert (occlusion(k1, k2, 1.0, mode=mode) >= occlusion(k1, k2, 0.5, mode=mode)).all()


def test_order_of_the_curvatures_does_not_matter():
    assert exact_occlusion(-2.0, 6.0, 0.5) == exact_occlusion(6.0, -2.0, 0.5)
    with pytest.raises(ValueError):
        occlusion(1.0, 1.0, 1.0, mode="fancy")
