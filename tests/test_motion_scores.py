"""The scores of AO in motion (engine/reference/sequence.py) on synthetic frames with known
answers: a surface sliding one pixel per frame, its newly uncovered column, noise per frame."""

from __future__ import annotations

import numpy as np
import pytest

from kurv.engine.reference.sequence import GHOST_FRAMES, Frame, sequence_scores

H, W = 6, 20


def _sliding(frames: int, estimate, reference=None) -> list[Frame]:
    """A plane at depth 2 moving right one pixel per frame: pixel (row, col) of frame k shows
    the point that pixel (row, col - 1) showed in frame k - 1; column 0 is newly uncovered."""
    motion = np.zeros((H, W, 3))
    motion[..., 0] = 1.0  # x right
    motion[..., 2] = 2.0
    depth = np.full((H, W), 2.0)
    out = []
    for k in range(frames):
        est = estimate(k)
        ref = np.zeros((H, W)) if reference is None else reference(k)
        out.append(Frame(est, ref, np.ones((H, W), bool), depth, motion))
    return out


def _pattern(k: int) -> np.ndarray:
    """A value fixed to the moving surface: the surface coordinate is col - k."""
    cols = np.arange(W)[None, :] - k
    return np.repeat(0.3 + 0.2 * np.sin(cols * 0.7), H, axis=0)


def test_an_estimate_that_moves_with_the_surface_does_not_flicker():
    scores = sequence_scores(_sliding(6, _pattern), settle=1)
    assert scores["flicker"] == pytest.approx(0.0, abs=1e-12)
    assert scores["temporal_error"] == pytest.approx(0.0, abs=1e-12)


def test_fresh_noise_every_frame_flickers_by_its_spread():
    rng = np.random.default_rng(3)
    noise = [rng.choice([-0.1, 0.1], size=(H, W)) for _ in range(40)]
    scores = sequence_scores(_sliding(40, lambda k: _pattern(k) + noise[k]), settle=1)
    # independent ±0.1 per frame: the difference is 0 or ±0.2, RMS 0.1 √2
    assert scores["flicker"] == pytest.approx(0.1 * np.sqrt(2), rel=0.08)


def test_ghosting_is_the_error_on_the_columns_just_uncovered():
    # error 1 on the columns uncovered in the last GHOST_FRAMES frames, 0 elsewhere
    def estimate(k):
        e = np.zeros((H, W))
        e[:, :min(k, GHOST_FRAMES)] = 1.0
        return e

    frames = 7
    scores = sequence_scores(_sliding(frames, estimate))
    assert scores["ghost_pixels"] == H * sum(min(k, GHOST_FRAMES) for k in range(1, frames))
    assert scores["ghosting"] == pytest.approx(1.0)


def test_lag_counts_the_frames_until_the_error_settles():
    levels = [0.5, 0.3, 0.12, 0.1, 0.1, 0.1, 0.1, 0.1]
    scores = sequence_scores(_sliding(len(levels), lambda k: np.full((H, W), levels[k])))
    assert scores["mae"] == pytest.approx(levels)
    assert scores["lag"] == 3  # 0.12 is 20 % above the later frames' 0.1


def test_an_accumulations_lag_is_net_of_the_views_drift():
    from kurv.engine.reference.sequence import relative_lag

    drift = [0.10 - 0.002 * k for k in range(12)]  # the view changes the error slowly
    filling = [d * (1.0 if k == 0 else 0.8 if k == 1 else 0.6) for k, d in enumerate(drift)]
    assert relative_lag(drift, drift) == 0
    assert relative_lag(filling, drift) == 2  # 0.8 is a third above the later ratio 0.6
