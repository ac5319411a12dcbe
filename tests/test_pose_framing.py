"""Framing an animated model (issue 24, item 6): a single ``--time`` shot is framed on its own
pose; a sequence keeps one camera for the clip, fitted to every pose of it.

CesiumMan (the bundled skinned walker, scenes/cesium_man.toml) has a fitted camera.
"""

from __future__ import annotations

import numpy as np
import pytest
from paths import SCENES

import kurv
from kurv.engine.scene.camera import Camera

SCENE = SCENES / "cesium_man.toml"
SIZE = (160, 120)

pytestmark = pytest.mark.gl


def _covered(depth: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    ys, xs = np.nonzero(depth)
    return xs, ys


@pytest.mark.parametrize("time", [0.0, 1.0])
def test_a_single_shot_is_framed_on_its_own_pose(gl, time):
    with kurv.open(SCENE, ctx=gl, size=SIZE, time=time) as scene:
        shot = scene.shot("depth")
        model = scene.stage.model
        assert model.pose_time == time
        # the camera is the fit to this pose's vertices, nothing else
        fitted = Camera.fit(model.sample_points(), SIZE[0] / SIZE[1], fov=40.0,
                            direction=(1.0, 0.3, 0.6))
        np.testing.assert_allclose(shot.camera.target, fitted.target, atol=1e-9)
        np.testing.assert_allclose(shot.camera.eye, fitted.eye, atol=1e-9)
        xs, ys = _covered(shot.arrays["depth"])
        # the figure is in the middle of the picture and touches no border
        assert abs((xs.min() + xs.max()) / 2 - SIZE[0] / 2) < 0.1 * SIZE[0]
        assert xs.min() > 0 and ys.min() > 0 and xs.max() < SIZE[0] - 1 and ys.max() < SIZE[1] - 1


def test_a_sequence_keeps_one_camera_that_frames_every_pose(gl):
    with kurv.open(SCENE, ctx=gl, size=SIZE, time=0.0) as scene:
        single = scene.shot().camera
        cameras, depths = set(), []
        for shot in scene.animation_shots(12, fps=6.0):
            cameras.add((shot.camera.eye, shot.camera.target))
            model = scene.stage.model  # in this frame's pose: render its depth from its camera
            frame = scene.stage.with_camera(shot.camera).with_pose(model.pose_clip,
                                                                   model.pose_time)
            depths.append(scene.offscreen.render(frame, ["depth"]).arrays["depth"])
        assert len(cameras) == 1  # one camera for the clip ...
        assert cameras != {(single.eye, single.target)}  # ... fitted to all of it
        assert scene.camera.eye == single.eye  # the session's camera is put back
    for depth in depths:  # every frame has the whole figure in view
        xs, ys = _covered(depth)
        assert xs.min() > 0 and ys.min() > 0
        assert xs.max() < SIZE[0] - 1 and ys.max() < SIZE[1] - 1
