"""Error metrics of an AO image against the reference, over the scored pixels and per region.

All metrics are on occlusion A in [0, 1] (the AO buffer itself, not a lit image), with the error
e = estimate - reference on the scored pixels (engine/reference/regions.py):

* MAE = mean |e|, RMSE = sqrt(mean e^2), bias = mean e (the mean signed error: positive means the
  effect over-occludes, negative that it misses occlusion).
* SSIM: scikit-image's `structural_similarity` (7x7 uniform window, K1 = 0.01, K2 = 0.03,
  data_range = 1) computed on the whole image with the background set to 0 in both, then the SSIM
  map averaged over the scored pixels whose whole window lies on geometry, so that the shared
  silhouette against the background does not count as agreement.
* artefact = the RMS over the scored pixels of e - G(e), where G is a 5x5 Gaussian filter
  (sigma = 1 pixel, cut at 2 sigma) normalised over the geometry (the background neither adds
  nor dilutes): the part of the error at spatial frequencies a blurred estimate would not have.
  Per-triangle facets, one-pixel speckle and sampling noise raise it; a smooth bias does not.
  The reference's own noise is in it too, equally for every effect.
* flip and echo: ꟻLIP and the false hard edges of engine/reference/perceptual.py (issue 19).

Empty selections give None (JSON null), never NaN.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import ndimage

from kurv.engine.reference.regions import REGIONS

SSIM_WINDOW = 7
ARTEFACT_SIGMA = 1.0  # pixels; with ARTEFACT_TRUNCATE = 2 the filter is 5x5
ARTEFACT_TRUNCATE = 2.0


def error_stats(estimate: np.ndarray, reference: np.ndarray,
                mask: np.ndarray) -> dict[str, float | None]:
    """MAE, RMSE and bias of `estimate` against `reference` over `mask`."""
    if not mask.any():
        return {"mae": None, "rmse": None, "bias": None}
    e = estimate[mask].astype(np.float64) - reference[mask].astype(np.float64)
    return {"mae": float(np.mean(np.abs(e))), "rmse": float(np.sqrt(np.mean(e * e))),
            "bias": float(np.mean(e))}


def masked_ssim(estimate: np.ndarray, reference: np.ndarray, geometry: np.ndarray,
                mask: np.ndarray) -> float | None:
    """Mean SSIM over the pixels of `mask` whose window lies inside `geometry` (or None)."""
    from skimage.metrics import structural_similarity  # scikit-image loads slowly

    inside = mask & ndimage.binary_erosion(geometry, np.ones((SSIM_WINDOW, SSIM_WINDOW)),
                                           border_value=1)
    if not inside.any() or min(geometry.shape) < SSIM_WINDOW:
        return None
    a = np.where(geometry, estimate, 0).astype(np.float64)
    b = np.where(geometry, reference, 0).astype(np.float64)
    _, ssim_map = structural_similarity(a, b, win_size=SSIM_WINDOW, data_range=1.0, full=True)
    return float(np.mean(ssim_map[inside]))


def high_pass_error(estimate: np.ndarray, reference: np.ndarray,
                    geometry: np.ndarray) -> np.ndarray:
    """e - G(e) on the geometry (0 elsewhere), with G the normalised 5x5 Gaussian above."""
    e = np.where(geometry, estimate.astype(np.float64) - reference.astype(np.float64), 0.0)
    blur = {"sigma": ARTEFACT_SIGMA, "truncate": ARTEFACT_TRUNCATE, "mode": "constant"}
    weight = ndimage.gaussian_filter(geometry.astype(np.float64), **blur)
    smooth = ndimage.gaussian_filter(e, **blur) / np.maximum(weight, 1e-12)
    return np.where(geometry, e - smooth, 0.0)


def artefact(estimate: np.ndarray, reference: np.ndarray, geometry: np.ndarray,
             mask: np.ndarray) -> float | None:
    """The RMS of `high_pass_error` over `mask` (or None)."""
    if not mask.any():
        return None
    hp = high_pass_error(estimate, reference, geometry)[mask]
    return float(np.sqrt(np.mean(hp * hp)))


def evaluate(estimate: np.ndarray, reference: np.ndarray, labels: np.ndarray,
             geometry: np.ndarray, flip: bool = True) -> dict:
    """All metrics of one effect: ``{"mae", "rmse", "bias", "ssim", "artefact", "flip",
    "echo", "regions": {...}}``.

    Args:
        estimate: the effect's A, (h, w).
        reference: the reference A, (h, w).
        labels: region labels from `engine.regions.classify` (0 = not scored).
        geometry: (h, w) bool, pixels with geometry (for the SSIM windows).
        flip: compute ꟻLIP (about a second per 640x480 image); False gives None.
    """
    from kurv.engine.reference import perceptual

    scored = labels > 0
    result: dict[str, Any] = dict(error_stats(estimate, reference, scored))
    result["ssim"] = masked_ssim(estimate, reference, geometry, scored)
    result["artefact"] = artefact(estimate, reference, geometry, scored)
    result["flip"] = perceptual.flip(estimate, reference, scored, geometry) if flip else None
    result["echo"] = perceptual.echo(estimate, reference, geometry, scored)
    result["regions"] = {name: error_stats(estimate, reference, labels == i + 1)
                         for i, name in enumerate(REGIONS)}
    return result
