"""`kurv compare --out DIR`: the picture grid and the arrays of a comparison.

compare.png has one row for the reference (its occlusion, the scored regions, its standard error)
and one row per effect (its occlusion; its error against the reference, with a colour bar shared
by all effects so that rows can be compared by eye; the error's histogram per region). Occlusion
is drawn as visibility 1 - A (white = open), as the ``ao`` view shows it.

The arrays are .npy files, row 0 at the top: reference.npy and reference_stderr.npy (float32),
regions.npy (uint8: 0 not scored, 1 smooth, 2 crease, 3 contact), and per effect <name>.npy and
<name>_error.npy (float32, estimate - reference, NaN off geometry). <name> is the variant label
with every character other than letters, digits, dot, minus and underscore made an underscore.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure  # the object API: no pyplot state, no GUI backend
from matplotlib.patches import Patch

from kurv.engine.output import OutputBatch, atomic_path, write_npy
from kurv.engine.reference.regions import REGIONS

BACKGROUND = "#8a94a6"  # pixels without geometry, in every panel
REGION_COLOURS = (BACKGROUND, "#4c9a4c", "#3f5fd8", "#d8483c")  # not scored, then REGIONS
PANEL_INCHES = 3.6


def file_stem(label: str) -> str:
    """A file name for a variant label, e.g. ``hbao_directions_4_steps_4``."""
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", label).strip("_")


def write_outputs(result, out: Path, batch: OutputBatch | None = None) -> list[Path]:
    """Write compare.png and the arrays into `out` (renamed into place at the end of `batch`,
    when given); returns the paths written."""
    geometry = result.geometry
    arrays = {"reference": result.reference.ao,
              "reference_stderr": result.reference.standard_error(),
              "regions": result.labels}
    for label, ao in result.images.items():
        arrays[file_stem(label)] = ao.astype(np.float32)
        arrays[f"{file_stem(label)}_error"] = np.where(
            geometry, ao - result.reference.ao, np.nan).astype(np.float32)
    written = []
    for name, array in arrays.items():
        write_npy(out / f"{name}.npy", array, batch=batch)
        written.append(out / f"{name}.npy")
    figure = out / "compare.png"
    _figure(result, figure, batch)
    return [figure, *written]


def _figure(result, path: Path, batch: OutputBatch | None = None) -> None:
    h, w = result.labels.shape
    rows = 1 + len(result.images)
    aspect = h / w
    fig = Figure(figsize=(3 * PANEL_INCHES, rows * PANEL_INCHES * aspect + 0.6),
                 layout="constrained")
    axes = fig.subplots(rows, 3, squeeze=False)
    ref = result.reference
    s = ref.settings
    fig.suptitle(f"{result.scene} {w}x{h}: radius {s.radius:g}, {s.spp} spp, {s.weighting}")
    _occlusion(fig, axes[0, 0], ref.ao, result.geometry, "reference")
    axes[0, 1].imshow(result.labels, cmap=ListedColormap(REGION_COLOURS), vmin=-0.5,
                      vmax=len(REGIONS) + 0.5, interpolation="nearest")
    axes[0, 1].set_title("scored regions")
    axes[0, 1].legend(handles=[Patch(color=c, label=n) for c, n in
                               zip(REGION_COLOURS[1:], REGIONS, strict=True)],
                      loc="lower right", fontsize="x-small")
    stderr = np.where(result.geometry, ref.standard_error(), np.nan)
    im = axes[0, 2].imshow(stderr, cmap=_cmap("magma"), interpolation="nearest")
    axes[0, 2].set_title("reference standard error")
    fig.colorbar(im, ax=axes[0, 2], shrink=0.8)
    errors = {label: np.where(result.geometry, ao - ref.ao, np.nan)
              for label, ao in result.images.items()}
    limit = _error_limit(errors.values(), result.labels > 0)
    for row, (label, ao) in enumerate(result.images.items(), start=1):
        _occlusion(fig, axes[row, 0], ao, result.geometry, label)
        im = axes[row, 1].imshow(errors[label], cmap=_cmap("RdBu_r"), vmin=-limit, vmax=limit,
                                 interpolation="nearest")
        scores = result.scores[label]
        axes[row, 1].set_title(f"error: MAE {scores['mae']:.3f}, bias {scores['bias']:+.3f}"
                               if scores["mae"] is not None else "error")
        fig.colorbar(im, ax=axes[row, 1], shrink=0.8)
        _histogram(axes[row, 2], errors[label], result.labels, limit)
    for ax in axes[:, :2].flat:
        ax.set_xticks([])
        ax.set_yticks([])
    axes[0, 2].set_xticks([])
    axes[0, 2].set_yticks([])
    with atomic_path(path, batch=batch) as tmp:
        fig.savefig(tmp, format="png", dpi=100)


def _histogram(ax, error: np.ndarray, labels: np.ndarray, limit: float) -> None:
    """The distribution of the signed error in each region (fraction of its pixels per bin)."""
    bins = np.linspace(-limit, limit, 41)
    for i, (name, colour) in enumerate(zip(REGIONS, REGION_COLOURS[1:], strict=True)):
        values = error[labels == i + 1]
        if values.size:
            ax.hist(np.clip(values, -limit, limit), bins=bins, histtype="step", color=colour,
                    label=name, weights=np.full(values.size, 1 / values.size))
    ax.axvline(0, color="black", linewidth=0.5)
    ax.set_xlabel("estimate - reference")
    ax.set_ylabel("fraction of the region")
    ax.set_title("error per region")
    ax.legend(fontsize="x-small")


def _occlusion(fig, ax, ao: np.ndarray, geometry: np.ndarray, title: str) -> None:
    im = ax.imshow(np.where(geometry, 1 - ao, np.nan), cmap=_cmap("gray"), vmin=0, vmax=1,
                   interpolation="nearest")
    ax.set_title(title)
    fig.colorbar(im, ax=ax, shrink=0.8, label="1 - A")


def _cmap(name: str):
    return colormaps[name].with_extremes(bad=BACKGROUND)


def _error_limit(errors, scored: np.ndarray) -> float:
    """A symmetric colour range covering the 99th percentile of |error| over all effects."""
    values = [np.abs(e[scored]) for e in errors if scored.any()]
    if not values:
        return 0.1
    return float(max(0.02, np.percentile(np.concatenate(values), 99)))
