"""Error metrics of an AO image against the reference, over the scored pixels and per region.

All metrics are on occlusion A in [0, 1] (the AO buffer itself, not a lit image), with the error
e = estimate - reference on the scored pixels (engine/reference/regions.py):

* MAE = mean |e|, RMSE = sqrt(mean e^2), bias = mean e (the mean signed error: positive means the
  effect over-occludes, negative that it misses occlusion).
* SSIM: scikit-image's `structural_similarity` (7x7 uniform window, K1 = 0.01, K2 = 0.03,
  data_range = 1) computed on the whole image with the background set to 0 in both, then the SSIM
  map averaged over the scored pixels whose whole window lies on geometry, so that the shared
  silhouette against the background does not count as agreement.

Empty selections give None (JSON null), never NaN.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from scipy import ndimage

from kurv.engine.reference.regions import REGIONS

SSIM_WINDOW = 7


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


def evaluate(estimate: np.ndarray, reference: np.ndarray, labels: np.ndarray,
             geometry: np.ndarray) -> dict:
    """All metrics of one effect: ``{"mae", "rmse", "bias", "ssim", "regions": {...}}``.

    Args:
        estimate: the effect's A, (h, w).
        reference: the reference A, (h, w).
        labels: region labels from `engine.regions.classify` (0 = not scored).
        geometry: (h, w) bool, pixels with geometry (for the SSIM windows).
    """
    scored = labels > 0
    result: dict[str, Any] = dict(error_stats(estimate, reference, scored))
    result["ssim"] = masked_ssim(estimate, reference, geometry, scored)
    result["regions"] = {name: error_stats(estimate, reference, labels == i + 1)
                         for i, name in enumerate(REGIONS)}
    return result
