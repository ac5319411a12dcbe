"""Which pixels an AO comparison scores, and the regions it splits them into.

Everything here is computed from the reference's own geometry (the points, geometric normals and
depths of engine/reference/raytrace.py `SurfaceHits`), never from an effect's buffers, so every
effect is scored on the same pixels. Definitions (docs/quality.md explains the choices):

* The radius footprint of pixel p is the disk of r_px(p) = radius * f / d(p) pixels around it,
  where f is the focal length in pixels and d(p) the linear view depth: the screen extent of the
  ball of radius `radius` around the visible point.
* Scored pixels: geometry, and a footprint that lies on screen (the distance to the image border
  is at least r_px(p), capped at `BORDER_CAP` of the shorter image side so that a close-up still
  leaves pixels to score). Screen-space effects cannot see occluders off screen.
* Depth edge between 4-neighbours p and q (both on geometry): their points are farther apart
  than a continuous surface allows, |Q - P| > `JUMP` * max over p, q of s / max(|N.V|,
  `GRAZING`), where s = d / f is a pixel's size at depth d and |N.V| the cosine between normal and
  view ray (a surface seen at a grazing angle stretches a pixel's footprint by 1 / |N.V|), and
  also |Q - P| > `STEP` * radius: a step much shorter than the radius is a bump at the AO's
  scale, not a discontinuity (so a finer image does not find more of them). The
  edge marks its far pixel, whose neighbourhood on screen is partly covered by a surface in front
  of it (contact or a halo), and also its near pixel when the two points are closer than
  `radius` (two surfaces in contact occlude each other). Silhouettes against the background are
  not depth edges: nothing behind them occludes.
* Crease edge: p and q are not a depth edge and their normals differ by more than `CREASE_DEG`
  (30 degrees, the usual feature-edge angle); it marks both pixels.
* Regions of scored pixels, from the marked pixels' visible points within `REACH` * radius
  (world units, in 3D) of the pixel's point P: *contact* (contact and discontinuity) when one of
  them is marked by a depth edge, else *crease* when one is marked by a crease edge, else
  *smooth*: the visible surface near P is one continuous piece without sharp features, the case
  a curvature model is made for. Half the radius, not all of it: an edge at the rim of the ball
  adds little occlusion, and counting it left almost nothing smooth on detailed models at their
  default radius (98 % contact on the dragon).

Every threshold is relative to the radius or to the pixel footprint, so the regions mean the
same at any radius and resolution. `STEP` and `REACH` were chosen on the bunny and the armadillo
(320x240 to 1280x960, their default radius) by the rule, written down first, that no region holds
more than 80 % or less than 1 % of the scored pixels; checked on the dragon and Sponza
(docs/quality.md).
"""

from __future__ import annotations

import math

import numpy as np
from scipy.spatial import cKDTree

from kurv.engine.reference.raytrace import SurfaceHits
from kurv.engine.scene.camera import Camera

REGIONS = ("smooth", "crease", "contact")
BORDER_CAP = 0.25
JUMP = 2.0
STEP = 0.25  # radii: a depth jump shorter than this is no depth edge
GRAZING = 0.1
CREASE_DEG = 30.0
REACH = 0.5  # radii: a pixel is near an edge when an edge point lies within this distance


def focal_pixels(camera: Camera, size: tuple[int, int]) -> float:
    """The focal length in pixels: pixels per world unit at depth 1."""
    return size[1] / 2 / math.tan(math.radians(camera.fov) / 2)


def footprint_pixels(hits: SurfaceHits, camera: Camera, size: tuple[int, int],
                     radius: float) -> np.ndarray:
    """r_px: the radius in pixels at each pixel's depth, (h, w); 0 on background."""
    depth = np.where(hits.mask, hits.depth, np.inf)
    return np.where(hits.mask, radius * focal_pixels(camera, size) / depth, 0.0)


def scored_pixels(hits: SurfaceHits, camera: Camera, size: tuple[int, int],
                  radius: float) -> np.ndarray:
    """Geometry whose radius footprint lies on screen (see the module docstring), (h, w) bool."""
    w, h = size
    x, y = np.arange(w) + 0.5, np.arange(h) + 0.5
    to_border = np.minimum(np.minimum(x, w - x)[None, :], np.minimum(y, h - y)[:, None])
    border = np.minimum(footprint_pixels(hits, camera, size, radius), BORDER_CAP * min(w, h))
    return hits.mask & (to_border >= border)


def edges(hits: SurfaceHits, camera: Camera, size: tuple[int, int], radius: float):
    """(depth-edge pixels, crease-edge pixels): (h, w) bool maps, as the module docstring says."""
    eye = np.asarray(camera.eye, dtype=np.float64)
    view = hits.points - eye
    view /= np.maximum(np.linalg.norm(view, axis=-1, keepdims=True), 1e-300)
    facing = np.abs(np.sum(hits.normals * view, axis=-1))
    # The largest step between neighbouring samples of a continuous surface at each pixel.
    reach = hits.depth / focal_pixels(camera, size) / np.maximum(facing, GRAZING)
    depth_edge = np.zeros_like(hits.mask)
    crease_edge = np.zeros_like(hits.mask)
    cos_crease = math.cos(math.radians(CREASE_DEG))
    for axis in (0, 1):
        a, b = _pairs(axis)
        both = hits.mask[a] & hits.mask[b]
        gap = np.linalg.norm(hits.points[a] - hits.points[b], axis=-1)
        jump = both & (gap > np.maximum(JUMP * np.maximum(reach[a], reach[b]), STEP * radius))
        a_far = hits.depth[a] > hits.depth[b]
        contact = gap < radius
        depth_edge[a] |= jump & (a_far | contact)
        depth_edge[b] |= jump & (~a_far | contact)
        bend = both & ~jump & (np.sum(hits.normals[a] * hits.normals[b], axis=-1) < cos_crease)
        crease_edge[a] |= bend
        crease_edge[b] |= bend
    return depth_edge, crease_edge


def _pairs(axis: int):
    """Index pairs (a, b) selecting every pixel and its next neighbour along `axis`."""
    if axis == 0:
        return (slice(None, -1), slice(None)), (slice(1, None), slice(None))
    return (slice(None), slice(None, -1)), (slice(None), slice(1, None))


def classify(hits: SurfaceHits, camera: Camera, size: tuple[int, int],
             radius: float) -> np.ndarray:
    """Region labels (h, w) uint8: 0 not scored, then 1 + the index in `REGIONS`."""
    scored = scored_pixels(hits, camera, size, radius)
    depth_edge, crease_edge = edges(hits, camera, size, radius)
    near_jump = _within(hits.points, scored, depth_edge, REACH * radius)
    near_crease = _within(hits.points, scored & ~near_jump, crease_edge, REACH * radius)
    labels = np.zeros(hits.mask.shape, dtype=np.uint8)
    labels[scored] = 1 + REGIONS.index("smooth")
    labels[scored & near_crease] = 1 + REGIONS.index("crease")
    labels[scored & near_jump] = 1 + REGIONS.index("contact")
    return labels


def _within(points: np.ndarray, which: np.ndarray, edge: np.ndarray,
            radius: float) -> np.ndarray:
    """Pixels of `which` whose point lies within `radius` (3D) of the point of an `edge` pixel."""
    out = np.zeros(which.shape, dtype=bool)
    if not edge.any() or not which.any():
        return out
    tree = cKDTree(points[edge])
    distance, _ = tree.query(points[which], k=1, distance_upper_bound=radius)
    out[which] = distance <= radius
    return out
