"""The colour maps of the depth and curvature views, and where a buffer's value falls on them.

Both maps come from matplotlib (imported only when a colour-mapped view is drawn or labelled):

* ``depth``: viridis, perceptually uniform and monotonic in lightness (it reads in greyscale and
  for colour-blind readers). The coordinate runs from the nearest point of the scene's bounding
  sphere (1, yellow) to its farthest (0, dark blue), so near is bright as in the old grey view.
* ``curvature``: RdBu_r, ColorBrewer's diverging red-blue with a white centre, for the signed
  mean curvature H = (k_max + k_min) / 2 (1/world units; positive = concave = red, the surfaces
  that occlude; negative = convex = blue; flat = white). The coordinate is
  1/2 + tanh(H x s x R) / 2 with s the composite's ``curvature_view_scale`` and R the scene's
  bounding radius, so the same shape reads the same at any scale and no value saturates.

The composite shader (shaders/composite.frag) samples the map as a 256 x 1 texture at these
coordinates; `legend_ticks` gives the values to write beside a colour bar (tools/legend.py draws
it into `kurv render`'s PNGs). The formulas here are the shader's; a test checks one against the
other.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cache

import numpy as np

LUT_SIZE = 256  # texels of a colour-map texture


@dataclass(frozen=True)
class ColourScale:
    """A view's colour map and what its ends mean, for a legend.

    Attributes:
        view: the view shown.
        colormap: the matplotlib colour map's name.
        title: what the colours show, with the unit.
        ticks: (map coordinate in [0, 1], label) pairs, in coordinate order.
    """

    view: str
    colormap: str
    title: str
    ticks: tuple[tuple[float, str], ...]


DEPTH_COLORMAP = "viridis"
CURVATURE_COLORMAP = "RdBu_r"


@cache
def lut(name: str) -> np.ndarray:
    """The colour map `name` as (LUT_SIZE, 3) float32 display (sRGB) values in [0, 1]."""
    from matplotlib import colormaps  # slow to import: only for a colour-mapped view

    values = colormaps[name](np.linspace(0.0, 1.0, LUT_SIZE))[:, :3]
    return np.ascontiguousarray(values, dtype=np.float32)


def lookup(name: str, t: np.ndarray | float) -> np.ndarray:
    """The colour at coordinate `t` (clamped to [0, 1]), interpolated between texels as the
    shader's linear filtering does; shape t.shape + (3,)."""
    table = lut(name)
    x = np.clip(np.asarray(t, dtype=np.float64), 0.0, 1.0) * (LUT_SIZE - 1)
    lo = np.floor(x).astype(int)
    hi = np.minimum(lo + 1, LUT_SIZE - 1)
    f = (x - lo)[..., None]
    return table[lo] * (1 - f) + table[hi] * f


def depth_coordinate(depth: np.ndarray | float, near: float, far: float) -> np.ndarray:
    """Depth view: 1 at `near`, 0 at `far` (linear depth, world units), clamped."""
    span = max(far - near, 1e-9)
    return np.clip(1.0 - (np.asarray(depth, dtype=np.float64) - near) / span, 0.0, 1.0)


def curvature_coordinate(mean_curvature: np.ndarray | float, scale: float,
                         radius: float) -> np.ndarray:
    """Curvature view: 1/2 + tanh(H s R) / 2 for mean curvature H (1/world units)."""
    return 0.5 + 0.5 * np.tanh(np.asarray(mean_curvature, dtype=np.float64) * scale * radius)


def legend_ticks(view: str, *, depth_range: tuple[float, float], radius: float,
                 curvature_scale: float) -> ColourScale | None:
    """The colour scale of `view` with the numbers of this frame, or None for a view without
    a colour map.

    Args:
        depth_range: the linear depths (world units) of the nearest and farthest points of the
            scene's bounding sphere, as the frame's ``u_depth_range``.
        radius: the scene's bounding radius (world units).
        curvature_scale: the composite's ``curvature_view_scale``.
    """
    if view == "depth":
        near, far = depth_range
        ticks = tuple((float(depth_coordinate(d, near, far)), _number(d))
                      for d in np.linspace(far, near, 5))
        return ColourScale(view, DEPTH_COLORMAP, "depth, world units (near = bright)", ticks)
    if view == "curvature":
        # Ticks near evenly spaced map coordinates, each at its rounded value's exact place.
        unit = 1.0 / (curvature_scale * radius)  # tanh(H s R) = tanh(H / unit)
        values = [float(np.arctanh(2 * t - 1)) * unit for t in (0.1, 0.3)]
        labels = [_number(h, signed=True) for h in values]
        rounded = [float(text) for text in labels]
        ticks = tuple((float(curvature_coordinate(h, curvature_scale, radius)), text)
                      for h, text in [*zip(rounded, labels, strict=True), (0.0, "0"),
                                      *((-h, _number(-h, signed=True)) for h in rounded[::-1])])
        return ColourScale(view, CURVATURE_COLORMAP,
                           "mean curvature, 1/world units (+ concave)", ticks)
    return None


def _number(x: float, signed: bool = False) -> str:
    """A tick label with three significant digits."""
    if x == 0:
        return "0"
    digits = max(0, 2 - int(math.floor(math.log10(abs(x)))))
    text = f"{x:+.{digits}f}" if signed else f"{x:.{digits}f}"
    return text
