"""The quadric model of curvature AO in numpy: the reference the shaders are tested against.

Hattori, Kubo and Morishima (GRAPP 2012) model the surface around a pixel as the quadric
z = ½(k_max x² + k_min y²) in its tangent frame, z along the normal, curvatures positive where
the surface bends towards the normal (concave, occluding). Along azimuth φ the normal curvature
is κ(φ) = k_max cos²φ + k_min sin²φ, and a ray leaving at elevation e hits the parabola
z = κρ²/2 within the radius r exactly when sin e <= c*(rκ) with

    c*(x) = (√(1 + x²) − 1) / x = x / (√(1 + x²) + 1)   (x > 0; c* = 0 for x <= 0).

The cosine-weighted occlusion is A = (1/2π) ∫ c*(rκ(φ))² dφ (docs/curvature-ao.md derives all
of this). This module computes it three ways:

  * `exact_occlusion`: what the shader computes (mode "exact"): a Gauss–Chebyshev rule in
    t = cos²φ on the occluding arc only, so saddles cost no accuracy.
  * `integrated_occlusion`: the same integral by adaptive quadrature (scipy), to 1e-10.
  * `raycast_occlusion`: brute force, cosine-distributed rays against the quadric itself.

`paper_occlusion` is the paper's simplified, isotropic form (mode "paper"). Every function takes
curvatures in 1/world units and the radius in world units, and broadcasts over arrays.
"""

from __future__ import annotations

from functools import cache

import numpy as np

MODES = ("exact", "paper")
DEFAULT_QUADRATURE = 6  # within 0.002 of the integral for |r k| <= 20 (docs/curvature-ao.md)

# The curvature pass writes this into both channels where a pixel has no neighbour on its own
# surface along some axis. It is "infinitely convex", so both modes give A = 0 (open) without a
# special case, and it stays finite after scaling (|x|² < 1e38 for radius x scale < 1e10).
NO_CURVATURE = -1.0e9


def horizon(x: np.ndarray) -> np.ndarray:
    """c*(x): the sine of the horizon elevation over the parabola of curvature x / r.

    Written as x / (√(1 + x²) + 1), which has no cancellation at small x and no division at 0.
    """
    x = np.maximum(np.asarray(x, dtype=np.float64), 0.0)
    return x / (np.sqrt(1.0 + x * x) + 1.0)


@cache
def chebyshev_nodes(n: int) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Chebyshev nodes s_i on [0, 1] (weight 1/√(s(1 − s))) and their weights √s_i / n.

    These are the values the shader's `u_nodes` uniform holds.
    """
    if n < 1:
        raise ValueError("the quadrature needs at least one node")
    s = 0.5 * (1.0 + np.cos((2.0 * np.arange(1, n + 1) - 1.0) * np.pi / (2.0 * n)))
    weights = np.sqrt(s) / n
    s.setflags(write=False)  # cached: shared by every caller
    weights.setflags(write=False)
    return s, weights


def exact_occlusion(k_max, k_min, radius, quadrature: int = DEFAULT_QUADRATURE) -> np.ndarray:
    """Cosine-weighted occlusion of the quadric, by the shader's quadrature.

    With t = cos²φ the normal curvature κ = k_min + (k_max − k_min) t is linear in t and
    dφ = dt / (2√(t(1 − t))), so A = (1/π) ∫₀¹ c*(rκ)² dt / √(t(1 − t)). Only the arc
    t ∈ [t₀, 1] where κ >= 0 occludes (t₀ = 0 at concave points, −k_min / (k_max − k_min) at
    saddles, 1 at convex points); mapping it onto [0, 1] with t = t₀ + (1 − t₀) s leaves a
    smooth integrand against the Chebyshev weight:

        A ≈ √(1 − t₀) / n · Σ c*(rκ(t_i))² √(s_i / t_i).

    At concave points this is the n-point Gauss–Chebyshev rule, exact for integrands that are
    polynomials of degree < 2n in κ.
    """
    k_max, k_min = _ordered(k_max, k_min)
    x_max, x_min = k_max * radius, k_min * radius
    span = x_max - x_min
    # As in the shader: span = 0 gives t0 = 0 (umbilic, k >= 0) or 1 (umbilic, k < 0).
    t0 = np.clip(-x_min / np.maximum(span, 1e-30), 0.0, 1.0)
    s, w = chebyshev_nodes(quadrature)
    t = t0[..., None] + (1.0 - t0[..., None]) * s
    x = x_min[..., None] + span[..., None] * t
    terms = horizon(x) ** 2 * w / np.sqrt(t)
    return np.sqrt(1.0 - t0) * terms.sum(axis=-1)


def paper_occlusion(k_max, k_min, radius) -> np.ndarray:
    """The paper's isotropic form: one horizon for all azimuths, from the mean of κ(φ).

    The mean of κ(φ) over φ is (k_max + k_min) / 2, so A = c*(r (k_max + k_min) / 2)². It agrees
    with the exact mode at umbilic points and gives 0 wherever k_max + k_min <= 0 (saddles
    included). docs/curvature-ao.md explains this reading of the paper's Eq. 8.
    """
    k_max, k_min = _ordered(k_max, k_min)
    return horizon(0.5 * (k_max + k_min) * radius) ** 2


def occlusion(k_max, k_min, radius, *, mode: str = "exact", curvature_scale: float = 1.0,
              quadrature: int = DEFAULT_QUADRATURE) -> np.ndarray:
    """What curvature_ao writes into ``ao_raw`` for these curvatures and parameters."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, not {mode!r}")
    k_max = np.asarray(k_max, dtype=np.float64) * curvature_scale
    k_min = np.asarray(k_min, dtype=np.float64) * curvature_scale
    if mode == "paper":
        return paper_occlusion(k_max, k_min, radius)
    return exact_occlusion(k_max, k_min, radius, quadrature)


def integrated_occlusion(k_max: float, k_min: float, radius: float) -> float:
    """The exact mode's integral by adaptive quadrature in φ (one point; about 1e-10)."""
    from scipy import integrate  # test-time only: scipy is slow to import

    k_max, k_min = (float(v) for v in _ordered(k_max, k_min))

    def integrand(phi):
        return horizon(radius * (k_max * np.cos(phi) ** 2 + k_min * np.sin(phi) ** 2)) ** 2

    kink = [np.arctan(np.sqrt(-k_max / k_min))] if k_max > 0 > k_min else None
    value, _ = integrate.quad(integrand, 0.0, np.pi / 2, points=kink, epsabs=1e-12,
                              epsrel=1e-10, limit=200)
    return float(value * 2.0 / np.pi)  # (1/2π) × 4 quarter periods


def raycast_occlusion(k_max: float, k_min: float, radius: float, rays: int = 1 << 16,
                      seed: int = 0) -> float:
    """Brute force: the fraction of cosine-distributed rays that hit the quadric within radius.

    A ray o + tω from the origin meets z = ½(k_max x² + k_min y²) where
    t ω_z = ½ t² (k_max ω_x² + k_min ω_y²), i.e. at t = 2 ω_z / (k_max ω_x² + k_min ω_y²) when
    that is positive. The directions are scrambled Sobol points mapped to the cosine-weighted
    hemisphere (Malley's method), so the error is well below 1e-3 for 2^16 rays.
    """
    from scipy.stats import qmc  # test-time only: scipy is slow to import

    u = qmc.Sobol(2, scramble=True, seed=seed).random(rays)
    rho, phi = np.sqrt(u[:, 0]), 2.0 * np.pi * u[:, 1]
    wx, wy = rho * np.cos(phi), rho * np.sin(phi)
    wz = np.sqrt(np.maximum(1.0 - rho * rho, 0.0))
    bend = k_max * wx * wx + k_min * wy * wy
    with np.errstate(divide="ignore", invalid="ignore"):
        t_hit = np.where(bend > 0, 2.0 * wz / bend, np.inf)
    return float(np.mean(t_hit <= radius))


def sphere_interior_occlusion(radius, rho) -> np.ndarray:
    """True cosine-weighted occlusion anywhere inside a sphere of radius rho: min(1, (r/2ρ)²).

    The quadric model gives c*(r/ρ)² there instead (0.1716 against 0.25 at r = ρ): the
    paraboloid is flatter than the sphere away from the point.
    """
    return np.minimum(1.0, (np.asarray(radius, dtype=np.float64) / (2.0 * rho)) ** 2)


def _ordered(k_max, k_min) -> tuple[np.ndarray, np.ndarray]:
    k_max = np.asarray(k_max, dtype=np.float64)
    k_min = np.asarray(k_min, dtype=np.float64)
    return np.maximum(k_max, k_min), np.minimum(k_max, k_min)
