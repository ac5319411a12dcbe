"""Measures of an AO image that see what a person sees: ꟻLIP, false hard edges ("echoes") and the
roundness of a contact shadow. Beside the pixel errors of engine/reference/metrics.py, which a
sparse, long, hard edge hardly moves (docs/quality.md "The quality suite" explains each).

* `flip`: NVIDIA's LDR-ꟻLIP (Andersson et al. 2020, the `flip-evaluator` package) of the
  visibility images 1 - A, shown as grey sRGB values in [0, 1] (as the ``ao`` view shows them),
  against the reference's; the background is the same in both (0), and the mean of the error map
  is taken over the scored pixels. The viewing condition is ꟻLIP's default, 67 pixels per degree.
* `echo`: the contrast-weighted length of the hard edges the estimate has and the reference does
  not, in A x image widths (a false step of contrast c across the whole width scores about c).
* `contact_symmetry`: the angular spread of a contact shadow's mean A at one distance from its
  centre, relative to that mean (0 for a round shadow).

Empty selections give None (JSON null), never NaN.
"""

from __future__ import annotations

import numpy as np
from scipy import ndimage

FLIP_PPD = 67.0  # ꟻLIP's default observer: 0.7 m from a 0.7 m wide 3840-pixel monitor

# The echo measure (see `edge_excess` and `echo`).
ECHO_SIGMA = 1.0  # pixels: the estimate's Gaussian derivative (grain is averaged, a step kept)
ECHO_REFERENCE_SIGMA = 2.0  # pixels: the reference's, wider to average its sampling noise
ECHO_TOLERANCE = 3  # pixels: how far from a reference edge an estimate's edge still counts as it
ECHO_FLOOR = 0.005  # scale-normalised gradient (A) below which an excess is no hard edge
ECHO_COHERENCE_SIGMA = 2.0  # pixels: the structure tensor's window (edges align, grain does not)
ECHO_MIN_LENGTH = 8  # pixels: the shortest run of excess that counts as an edge, not grain


def flip(estimate: np.ndarray, reference: np.ndarray, mask: np.ndarray,
         geometry: np.ndarray | None = None) -> float | None:
    """Mean LDR-ꟻLIP error over `mask` of the visibility images 1 - A (background 0)."""
    if not mask.any():
        return None
    import flip_evaluator  # a compiled extension: loaded when used

    where = mask if geometry is None else geometry
    images = [np.repeat(np.where(where, 1.0 - np.clip(a, 0.0, 1.0), 0.0)[..., None], 3,
                        axis=2).astype(np.float32) for a in (reference, estimate)]
    error_map, _, _ = flip_evaluator.evaluate(images[0], images[1], "LDR", inputsRGB=True,
                                              applyMagma=False, computeMeanError=False,
                                              parameters={"ppd": FLIP_PPD})
    error = np.asarray(error_map, dtype=np.float64)
    if error.ndim == 3:
        error = error[..., 0]
    return float(error[mask].mean())


def _filled(values: np.ndarray, geometry: np.ndarray) -> np.ndarray:
    """`values` with every background pixel given its nearest geometry pixel's value, so that
    filters see no step at the silhouette against the background."""
    if geometry.all() or not geometry.any():
        return values.astype(np.float64)
    index = ndimage.distance_transform_edt(~geometry, return_distances=False,
                                           return_indices=True)
    return values.astype(np.float64)[tuple(index)]


def scale_normalised_gradient(filled: np.ndarray, sigma: float) -> np.ndarray:
    """sigma |grad (G_sigma * filled)| (Lindeberg's normalisation: a step of contrast c peaks at
    c / sqrt(2 pi) at every sigma, while sampling noise falls as 1 / sigma); `filled` is an
    image through `_filled`."""
    return sigma * ndimage.gaussian_gradient_magnitude(filled, sigma)


def reference_edges(reference: np.ndarray, geometry: np.ndarray) -> np.ndarray:
    """The reference's edge strength near each pixel: the maximum over a (2t + 1)^2 window
    (t = ECHO_TOLERANCE) of its scale-normalised gradient at ECHO_REFERENCE_SIGMA = 2 pixels,
    where its sampling noise is averaged. The window lets an edge the reference has lie a few
    pixels off in the estimate. (One array per reference: pass it to `echo` for every effect.)"""
    s_ref = scale_normalised_gradient(_filled(reference, geometry), ECHO_REFERENCE_SIGMA)
    return ndimage.maximum_filter(s_ref, size=2 * ECHO_TOLERANCE + 1)


def edge_excess(estimate: np.ndarray, edges: np.ndarray, geometry: np.ndarray) -> np.ndarray:
    """Per pixel, how much sharper the estimate's edges are than the reference's anywhere near
    (>= 0): (s_E - `edges`) x the estimate's coherence.

    s_E is the smaller of the estimate's scale-normalised gradients at sigma = 1 and 2 pixels:
    a step keeps its height at both (and the narrow profile of sigma = 1), grain and soft ramps
    lose at one of them. `edges` is `reference_edges`. The coherence (below) keeps edges and
    drops what is left of grain."""
    filled = _filled(estimate, geometry)
    s_est = np.minimum(scale_normalised_gradient(filled, ECHO_SIGMA),
                       scale_normalised_gradient(filled, 2 * ECHO_SIGMA))
    return np.maximum(s_est - edges, 0.0) * coherence(filled)


def coherence(filled: np.ndarray) -> np.ndarray:
    """((l1 - l2) / (l1 + l2))^2 of the structure tensor (the gradients at ECHO_SIGMA, averaged
    over a Gaussian window of ECHO_COHERENCE_SIGMA): about 1 along an edge, where the gradients
    agree in direction, and small in grain, whose gradients point every way (0 where flat);
    `filled` is an image through `_filled`."""
    a = filled
    gy = ndimage.gaussian_filter(a, ECHO_SIGMA, order=(1, 0))
    gx = ndimage.gaussian_filter(a, ECHO_SIGMA, order=(0, 1))
    jxx, jyy, jxy = (ndimage.gaussian_filter(p, ECHO_COHERENCE_SIGMA)
                     for p in (gx * gx, gy * gy, gx * gy))
    trace = jxx + jyy
    return np.where(trace > 1e-12, ((jxx - jyy) ** 2 + 4 * jxy ** 2)
                    / np.maximum(trace, 1e-12) ** 2, 0.0)


def echo_edges(estimate: np.ndarray, reference: np.ndarray, geometry: np.ndarray,
               mask: np.ndarray, edges: np.ndarray | None = None) -> np.ndarray:
    """The excess (`edge_excess`) on the pixels of `mask` that belong to a false edge: a
    connected run of pixels whose excess passes ECHO_FLOOR, at least ECHO_MIN_LENGTH pixels
    long (its bounding box's longer side); 0 elsewhere. `edges`: `reference_edges` of
    `reference`, computed here when None."""
    if edges is None:
        edges = reference_edges(reference, geometry)
    excess = np.where(mask, edge_excess(estimate, edges, geometry), 0.0)
    components, count = ndimage.label(excess > ECHO_FLOOR, structure=np.ones((3, 3)))
    if count == 0:
        return excess * 0.0
    boxes = ndimage.find_objects(components)
    extent = np.array([0] + [max(b[0].stop - b[0].start, b[1].stop - b[1].start)
                             for b in boxes])
    return np.where(extent[components] >= ECHO_MIN_LENGTH, excess, 0.0)


def echo(estimate: np.ndarray, reference: np.ndarray, geometry: np.ndarray,
         mask: np.ndarray, edges: np.ndarray | None = None) -> float | None:
    """False hard edges: the summed excess gradient of `echo_edges`, divided by the image width.

    Across an edge the excess gradient sums to about its contrast less the reference's slope,
    so the sum over the edge's pixels is contrast x length: an echo of contrast c across the
    whole image width scores about c - ECHO_FLOOR x its width in pixels (a few pixels).
    """
    if not mask.any():
        return None
    return float(echo_edges(estimate, reference, geometry, mask, edges).sum() / mask.shape[1])


def contact_symmetry(ao: np.ndarray, points: np.ndarray, mask: np.ndarray, centre,
                     normal, distance: float, width: float,
                     bins: int = 48) -> dict[str, float] | None:
    """How round a contact shadow is at `distance` from its centre.

    The pixels of `mask` whose surface point (`points`, (h, w, 3) world units) lies in the plane
    through `centre` with `normal`, between `distance` - width / 2 and `distance` + width / 2 of
    it, are put in `bins` equal sectors by their angle about the normal; each sector's mean A is
    taken. Returns ``{"mean": m, "spread": (max - min) / m, "sectors": k}`` with m the mean of the
    sector means and k the sectors with pixels, or None when fewer than three quarters of the
    sectors have pixels or m is 0.
    """
    n = np.asarray(normal, float)
    n = n / np.linalg.norm(n)
    d = points.reshape(-1, 3).astype(np.float64) - np.asarray(centre, float)
    height = d @ n
    planar = d - np.outer(height, n)
    radial = np.linalg.norm(planar, axis=1)
    select = (mask.ravel() & (np.abs(height) < 0.25 * width)
              & (np.abs(radial - distance) <= width / 2))
    if not select.any():
        return None
    u = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
    u /= np.linalg.norm(u)
    v = np.cross(n, u)
    angle = np.arctan2(planar[select] @ v, planar[select] @ u)
    sector = np.minimum(((angle + np.pi) / (2 * np.pi) * bins).astype(int), bins - 1)
    values = ao.ravel()[select].astype(np.float64)
    counts = np.bincount(sector, minlength=bins)
    sums = np.bincount(sector, weights=values, minlength=bins)
    filled = counts > 0
    if filled.sum() < 0.75 * bins:
        return None
    means = sums[filled] / counts[filled]
    mean = float(means.mean())
    if mean <= 0:
        return None
    return {"mean": mean, "spread": float((means.max() - means.min()) / mean),
            "sectors": int(filled.sum())}
