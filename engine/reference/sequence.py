"""AO in motion: an effect's error over a sequence of frames, frame by frame against the
per-frame reference, and what the motion does to it (flicker, ghosting, lag).

Per frame k the inputs are the effect's A_k, the reference R_k, the scored pixels S_k and the
frame's motion vectors (the G-buffer's ``motion`` export: where each pixel's surface point was in
frame k - 1, in pixels, and its depth there) with the previous frame's linear depth. Pixel p of
frame k was *visible* in frame k - 1 when its reprojected position q lies on the screen and the
depth there matches where the point was (within `DEPTH_TOLERANCE` of it); the reprojection follows
the camera and skinned or morphed surfaces alike. With e = A - R:

  * ``mae``: the MAE of each frame over its scored pixels; ``mean_mae`` their mean.
  * ``flicker``: the RMS over frames k >= `settle` and their pixels visible in both frames (all
    four bilinear neighbours of q scored and at the point's depth) of A_k(p) - bilinear(A_k-1, q):
    how much the effect's value at a surface point changes from one frame to the next. The true
    AO of a point does not depend on the view, so under camera motion all of it is the effect's
    (noise that moves with the screen, a tile that crawls); a deforming model's own change over
    one frame is in it too (small at 24 fps). No reference enters: no reference noise either.
  * ``temporal_error``: the same with the error, e_k(p) - bilinear(e_k-1, q) (engine/reference/
    temporal.py's measure, reprojected by the motion vectors): 0 for an error that stays on the
    surface; it carries the per-frame reference's own noise (about √2 x its standard error) as
    a floor common to every effect.
  * ``ghosting``: the MAE over the pixels disoccluded in this frame or the `GHOST_FRAMES` - 1
    frames before (a pixel not visible in the previous frame has age 0; a visible one its
    previous position's age + 1; frame 0, a cut, counts as old): where a temporal filter has no
    history yet, or smears an old surface's history over a new one.
  * ``lag``: the frames after the cut (frame 0) until the MAE of a frame first comes within
    `SETTLE_MARGIN` of the mean MAE of the frames after it: how long an effect needs to settle
    after a cut. Along a sequence the view or the pose changes the error too; `settling` takes
    that out by measuring an accumulating effect's MAE relative to the same effect's without
    accumulation, frame by frame.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from kurv.engine.reference.temporal import bilinear

DEPTH_TOLERANCE = 0.03  # relative depth difference of "the same surface point"
GHOST_FRAMES = 4  # a pixel counts as recently disoccluded for this many frames
SETTLE_MARGIN = 1.1  # the error has settled within 10 % of its final level
OLD = 1 << 20  # the age of a pixel seen since the cut


@dataclass
class Frame:
    """One frame of a sequence as the metrics need it (arrays with row 0 at the top)."""

    estimate: np.ndarray  # (h, w) A
    reference: np.ndarray  # (h, w) reference A
    scored: np.ndarray  # (h, w) bool
    depth: np.ndarray  # (h, w) linear depth, 0 on the background
    motion: np.ndarray  # (h, w, 3): dx, dy (pixels, x right, y up), the previous depth


def reprojected(frame: Frame) -> tuple[np.ndarray, np.ndarray]:
    """Each pixel's position in the previous frame: (row, col) as floats, pixel-centre
    coordinates of the arrays (row 0 at the top)."""
    h, w = frame.depth.shape
    rows, cols = np.mgrid[0:h, 0:w].astype(np.float64)
    # window x = col + 0.5 and y = h - 1 - row + 0.5; the point was at (x - dx, y - dy)
    return rows + frame.motion[..., 1], cols - frame.motion[..., 0]


def visibility(frame: Frame, prev: Frame) -> tuple[np.ndarray, np.ndarray, np.ndarray,
                                                      np.ndarray]:
    """(visible: the nearest texel of q shows the point, both-ways: all four bilinear
    neighbours of q are scored and show it, row, col of q)."""
    h, w = frame.depth.shape
    row, col = reprojected(frame)
    z = frame.motion[..., 2]
    inside = frame.scored & (row >= 0) & (row <= h - 1) & (col >= 0) & (col <= w - 1)
    r = np.where(inside, row, 0.0)
    c = np.where(inside, col, 0.0)

    def same(rr: np.ndarray, cc: np.ndarray) -> np.ndarray:
        d = prev.depth[rr, cc]
        return (d > 0) & (np.abs(d - z) <= DEPTH_TOLERANCE * z)

    nearest = same(np.rint(r).astype(int), np.rint(c).astype(int))
    visible = inside & nearest
    r0 = np.clip(np.floor(r).astype(int), 0, h - 2)
    c0 = np.clip(np.floor(c).astype(int), 0, w - 2)
    both = visible.copy()
    for dr in (0, 1):
        for dc in (0, 1):
            both &= prev.scored[r0 + dr, c0 + dc] & same(r0 + dr, c0 + dc)
    return visible, both, row, col


def settling(mae: Sequence[float]) -> int | None:
    """The first frame whose value is within `SETTLE_MARGIN` of the mean of the frames after it
    (None for fewer than two frames or none such)."""
    return next((k for k in range(len(mae) - 1)
                 if mae[k] <= SETTLE_MARGIN * float(np.mean(mae[k + 1:]))), None)


def relative_lag(mae: Sequence[float], without: Sequence[float]) -> int | None:
    """The lag of an accumulating effect whose MAE per frame is `mae`, against the same
    effect's MAE `without` accumulation on the same frames: `settling` of their ratio."""
    return settling([m / w if w > 0 else 1.0 for m, w in zip(mae, without, strict=True)])


def sequence_scores(frames: Sequence[Frame], settle: int = 8) -> dict:
    """The scores of the module docstring for one effect's frames: ``mae`` (per frame),
    ``mean_mae``, ``flicker``, ``temporal_error``, ``ghosting`` (and ``ghost_pixels``, how many
    it averages) and ``lag``. `settle`: the first frame of the flicker (frames after the cut
    converge; the lag measures that), lowered to 1 for short sequences."""
    mae = []
    for f in frames:
        e = np.abs(f.estimate.astype(np.float64) - f.reference)[f.scored]
        mae.append(float(e.mean()) if e.size else float("nan"))
    settle = settle if len(frames) >= 2 * settle else 1
    flicker_sum, flicker_n = 0.0, 0
    temporal_sum = 0.0
    ghost_sum, ghost_n = 0.0, 0
    age = np.full(frames[0].depth.shape, OLD, dtype=np.int64) if frames else None
    for k in range(1, len(frames)):
        f, prev = frames[k], frames[k - 1]
        visible, both, row, col = visibility(f, prev)
        e_now = f.estimate.astype(np.float64) - f.reference
        if k >= settle and both.any():
            e_prev = prev.estimate.astype(np.float64) - prev.reference
            d = e_now[both] - bilinear(e_prev, row[both], col[both])
            temporal_sum += float(np.sum(d * d))
            a = f.estimate[both].astype(np.float64) - bilinear(
                prev.estimate.astype(np.float64), row[both], col[both])
            flicker_sum += float(np.sum(a * a))
            flicker_n += d.size
        assert age is not None
        h, w = f.depth.shape
        rn = np.clip(np.rint(np.where(visible, row, 0)).astype(int), 0, h - 1)
        cn = np.clip(np.rint(np.where(visible, col, 0)).astype(int), 0, w - 1)
        age = np.where(visible, np.minimum(age[rn, cn] + 1, OLD), 0)
        ghost = f.scored & (age < GHOST_FRAMES)
        ghost_sum += float(np.abs(e_now[ghost]).sum())
        ghost_n += int(ghost.sum())
    finite = [m for m in mae if math.isfinite(m)]
    lag = settling(mae)
    return {"mae": mae, "mean_mae": float(np.mean(finite)) if finite else None,
            "flicker": math.sqrt(flicker_sum / flicker_n) if flicker_n else None,
            "temporal_error": math.sqrt(temporal_sum / flicker_n) if flicker_n else None,
            "ghosting": ghost_sum / ghost_n if ghost_n else None, "ghost_pixels": ghost_n,
            "lag": lag}
