"""Sample directions over the hemisphere around a normal, for the ray-traced reference AO.

Every pixel uses the same 2D Sobol' point set of `spp` points (for a power of two, a (0, m, 2)-net:
each of its elementary intervals holds exactly one point), digitally shifted by two 32-bit words
hashed from the pixel's index. A digital shift (XOR of the points' binary digits) keeps the net
structure, makes every point uniformly distributed, so the estimate stays unbiased, and makes the
pixels' errors independent: the image has noise, not a pattern. Because the shift depends only on
the pixel index, results do not depend on how pixels are split into chunks or workers.

The points map to directions with the usual area-preserving maps (Pharr, Jakob and Humphreys,
PBRT, section 13.6): cosine-weighted (Malley's method: a uniform point on the unit disk lifted to
the hemisphere, pdf cos(theta) / pi) or uniform in solid angle (cos(theta) = u1, pdf 1 / 2pi).
The tangent frame is the branchless orthonormal basis of Duff et al., "Building an Orthonormal
Basis, Revisited" (JCGT 6(1), 2017).
"""

from __future__ import annotations

import math

import numpy as np

from kurv.engine.reference import WEIGHTINGS

_TWO_32 = float(2**32)
_GOLDEN = 0x9E3779B97F4A7C15  # 2^64 / golden ratio: spreads consecutive seeds


def sobol_net(spp: int) -> np.ndarray:
    """The first `spp` points of the 2D Sobol' sequence as 32-bit integers (spp, 2), uint32."""
    from scipy.stats import qmc  # imported here: scipy.stats takes most of a second to load

    m = max(0, math.ceil(math.log2(spp)))
    points = qmc.Sobol(d=2, scramble=False).random_base2(m)[:spp]
    return (points * _TWO_32).astype(np.uint64).astype(np.uint32)  # exact: k / 2^m


def _mix64(x: np.ndarray) -> np.ndarray:
    """splitmix64's finaliser: a well-spread 64-bit hash of each integer (uint64 arithmetic)."""
    x = (x ^ (x >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    x = (x ^ (x >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    return x ^ (x >> np.uint64(31))


def shifted_points(net: np.ndarray, pixel_ids: np.ndarray, seed: int = 0) -> np.ndarray:
    """Each pixel's digitally shifted copy of `net`, as floats in (0, 1): (n, spp, 2) float32."""
    keys = _mix64(pixel_ids.astype(np.uint64) + np.uint64(seed * _GOLDEN % 2**64))
    shifts = np.stack([keys & np.uint64(0xFFFFFFFF), keys >> np.uint64(32)], axis=-1)
    bits = net[None, :, :] ^ shifts[:, None, :].astype(np.uint32)
    # The top 24 bits (float32's precision), centred in their interval: never 0 or 1.
    return ((bits >> np.uint32(8)).astype(np.float32) + np.float32(0.5)) * np.float32(2.0**-24)


def tangent_frames(normals: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit tangents (t, b) with (t, b, n) right-handed and orthonormal, for unit `normals`."""
    nx, ny, nz = normals[:, 0], normals[:, 1], normals[:, 2]
    sign = np.where(nz >= 0, 1.0, -1.0)
    a = -1.0 / (sign + nz)
    b = nx * ny * a
    t = np.stack([1 + sign * nx * nx * a, sign * b, -sign * nx], axis=1)
    bt = np.stack([b, sign + ny * ny * a, -ny], axis=1)
    return t, bt


def hemisphere_directions(
    normals: np.ndarray,
    pixel_ids: np.ndarray,
    net: np.ndarray,
    weighting: str = "cosine",
    seed: int = 0,
) -> np.ndarray:
    """Unit directions (n, spp, 3), float32, in the hemisphere around each of `normals`.

    Args:
        normals: (n, 3) unit normals.
        pixel_ids: (n,) integer index of each pixel (selects its digital shift).
        net: the (spp, 2) uint32 point set from `sobol_net`.
        weighting: "cosine" (pdf cos(theta) / pi) or "uniform" (pdf 1 / 2pi).
        seed: changes every pixel's shift.
    """
    if weighting not in WEIGHTINGS:
        raise ValueError(f"weighting must be one of {', '.join(WEIGHTINGS)}, not '{weighting}'")
    u = shifted_points(net, pixel_ids, seed)
    u1, phi = u[..., 0], np.float32(2 * np.pi) * u[..., 1]
    if weighting == "cosine":
        sin_theta, cos_theta = np.sqrt(u1), np.sqrt(1 - u1)
    else:
        cos_theta = u1
        sin_theta = np.sqrt(1 - u1 * u1)
    x, y = sin_theta * np.cos(phi), sin_theta * np.sin(phi)
    n = normals.astype(np.float64)
    t, b = (v.astype(np.float32) for v in tangent_frames(n))
    out = x[..., None] * t[:, None]
    out += y[..., None] * b[:, None]
    out += cos_theta[..., None] * n.astype(np.float32)[:, None]
    return out
