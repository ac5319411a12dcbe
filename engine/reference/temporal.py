"""Temporal error of an AO effect over a short camera orbit: does its error stay on the surface?

For consecutive views k and k + 1 of an orbit, every scored pixel p of view k + 1 sees the world
point X (the reference's primary hit). X is projected into view k at the sub-pixel position q;
the pair counts as *visible in both* when the four texels around q are scored in view k, their
hits lie within `REACH` pixel footprints of X and their normals within 30 degrees of X's (so a
point hidden in view k, or one next to a depth step or a crease there, is left out). With
e = estimate - reference in each view, the temporal error of the pair is

    e_{k+1}(p) - bilinear(e_k, q),

the change of the effect's A at a surface point minus the reference's change there: 0 for an
effect that equals the reference in every view, and also 0 for one whose error moves with the
surface (a fixed bias, a static darkening); crawling facets, flicker and samples that jump
between texels as the view turns make it large. `temporal_error` reports its RMS over all
pairs. The reference's own noise is per pixel, not per surface point, so it adds the same floor
to every effect (about √2 x its standard error).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np

from kurv.engine.reference.raytrace import SurfaceHits
from kurv.engine.reference.regions import GRAZING, focal_pixels
from kurv.engine.scene.camera import Camera

REACH = 2.0  # pixel footprints (stretched at grazing angles as in engine/reference/regions.py)
SAME_FACING = 0.866  # cosine of 30 degrees, the crease angle of engine/reference/regions.py


def orbit_cameras(camera: Camera, views: int, step_deg: float = 1.0) -> list[Camera]:
    """`views` cameras `step_deg` apart, turned about the target around the camera's up axis."""
    target = np.asarray(camera.target, dtype=np.float64)
    up = np.asarray(camera.up, dtype=np.float64)
    up /= np.linalg.norm(up)
    offset = np.asarray(camera.eye, dtype=np.float64) - target
    cameras = [camera]  # view 0 is the camera itself, bit for bit (the reference cache's key)
    for k in range(1, views):
        a = math.radians(step_deg * k)
        # Rodrigues' rotation of the eye offset about `up`.
        turned = (offset * math.cos(a) + np.cross(up, offset) * math.sin(a)
                  + up * np.dot(up, offset) * (1 - math.cos(a)))
        cameras.append(Camera(eye=tuple(float(v) for v in target + turned),
                              target=camera.target, up=camera.up, fov=camera.fov,
                              near=camera.near, far=camera.far))
    return cameras


def reproject(hits_next: SurfaceHits, hits_prev: SurfaceHits, camera_prev: Camera,
              size: tuple[int, int], scored_prev: np.ndarray, scored_next: np.ndarray):
    """Where the scored pixels of the next view were in the previous one.

    Returns (pixels of the next view visible in both (h, w) bool, row and column of their
    points in the previous view as floats, pixel-centre coordinates: row 0.0 is the top row).
    """
    w, h = size
    m = np.array(camera_prev.projection(w / h)) @ np.array(camera_prev.view_matrix())
    x = hits_next.points
    clip = x @ m[:3, :3].T + m[:3, 3]
    cw = x @ m[3, :3] + m[3, 3]
    with np.errstate(divide="ignore", invalid="ignore"):
        col = ((clip[..., 0] / cw) + 1) / 2 * w - 0.5
        row = (1 - clip[..., 1] / cw) / 2 * h - 0.5
    ok = scored_next & (cw > 0) & np.isfinite(col) & np.isfinite(row)
    ok &= (col >= 0) & (col <= w - 1) & (row >= 0) & (row <= h - 1)
    c0 = np.clip(np.floor(np.where(ok, col, 0)).astype(int), 0, w - 2)
    r0 = np.clip(np.floor(np.where(ok, row, 0)).astype(int), 0, h - 2)
    for dr in (0, 1):
        for dc in (0, 1):
            ok &= scored_prev[r0 + dr, c0 + dc]
    eye = np.asarray(camera_prev.eye, dtype=np.float64)
    for dr in (0, 1):  # each of the four texels must show the same surface as X
        for dc in (0, 1):
            rn, cn = r0 + dr, c0 + dc
            view = hits_prev.points[rn, cn] - eye
            view /= np.maximum(np.linalg.norm(view, axis=-1, keepdims=True), 1e-300)
            facing = np.abs(np.sum(hits_prev.normals[rn, cn] * view, axis=-1))
            reach = REACH * hits_prev.depth[rn, cn] / focal_pixels(camera_prev, size) \
                / np.maximum(facing, GRAZING)
            ok &= np.linalg.norm(hits_prev.points[rn, cn] - x, axis=-1) <= reach
            ok &= np.sum(hits_prev.normals[rn, cn] * hits_next.normals, axis=-1) > SAME_FACING
    return ok, row, col


def bilinear(image: np.ndarray, row: np.ndarray, col: np.ndarray) -> np.ndarray:
    """`image` at fractional (row, col) pixel-centre coordinates (inside the image)."""
    h, w = image.shape
    r0 = np.clip(np.floor(row).astype(int), 0, h - 2)
    c0 = np.clip(np.floor(col).astype(int), 0, w - 2)
    fr, fc = row - r0, col - c0
    top = image[r0, c0] * (1 - fc) + image[r0, c0 + 1] * fc
    bottom = image[r0 + 1, c0] * (1 - fc) + image[r0 + 1, c0 + 1] * fc
    return top * (1 - fr) + bottom * fr


def temporal_error(estimates: Sequence[np.ndarray], references: Sequence[np.ndarray],
                   hits: Sequence[SurfaceHits], cameras: Sequence[Camera],
                   scored: Sequence[np.ndarray], size: tuple[int, int]) -> float | None:
    """RMS over consecutive view pairs of e_{k+1}(p) - bilinear(e_k, q) (module docstring).

    None when fewer than two views or no pixel is visible in both views of any pair.
    """
    total, count = 0.0, 0
    for k in range(len(estimates) - 1):
        ok, row, col = reproject(hits[k + 1], hits[k], cameras[k], size, scored[k],
                                 scored[k + 1])
        if not ok.any():
            continue
        e_prev = estimates[k].astype(np.float64) - references[k].astype(np.float64)
        e_next = estimates[k + 1].astype(np.float64) - references[k + 1].astype(np.float64)
        d = e_next[ok] - bilinear(e_prev, row[ok], col[ok])
        total += float(np.sum(d * d))
        count += d.size
    return math.sqrt(total / count) if count else None
