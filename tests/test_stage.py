"""The headless renderer holds no configuration (engine/render/offscreen.py): a `Stage` is a
value, a variant or another view is a changed copy that leaves the original as it was, the
`HeadlessTarget` frees what it made, and a `Session` changes only when a whole `set` works.
"""

from __future__ import annotations

import numpy as np
import pytest
from gl_objects import count_gl_objects
from paths import SCENES

import kurv
from kurv.effects import default_config
from kurv.engine.config import SETTINGS
from kurv.engine.errors import KurvError
from kurv.engine.params import Override
from kurv.engine.reference.temporal import orbit_cameras
from kurv.engine.render.offscreen import HeadlessTarget
from kurv.engine.scene.scene_file import SceneFile

SIZE = (96, 72)


def _ao(offscreen, stage) -> np.ndarray:
    return offscreen.render(stage, ("ao",)).arrays["ao"]


def test_a_variant_is_a_value_and_leaves_the_stage_as_it_was(offscreen, gl):
    scene = SceneFile.load(SCENES / "box_corner.toml", default_config())
    stage = offscreen.stage(scene, size=SIZE, effect="ssao")
    first = _ao(offscreen, stage)
    variant = stage.with_config(offscreen.check(
        stage.config.with_layer([Override("ssao", "samples", 4),
                                 Override(SETTINGS, "effect", "hbao")]), stage.camera))
    assert stage.config.settings.effect == "ssao" and stage.config.of("ssao").samples == 16
    other = _ao(offscreen, variant)
    assert np.abs(other - first).max() > 0.01  # another estimator: another picture
    np.testing.assert_array_equal(_ao(offscreen, stage), first)  # the stage renders as before
    # ... and the same variant made again (another value, equal) renders the same picture
    again = stage.with_config(stage.config.with_layer(
        [Override("ssao", "samples", 4), Override(SETTINGS, "effect", "hbao")]))
    np.testing.assert_array_equal(_ao(offscreen, again), other)
    for name in ("config", "camera", "model", "configure"):
        assert not hasattr(offscreen, name)  # the renderer keeps none of it


def test_another_view_and_another_pose_are_this_frames_only(offscreen, gl):
    scene = SceneFile.load(SCENES / "cesium_man.toml", default_config())
    stage = offscreen.stage(scene, size=SIZE, effect="curvature_ao")
    depth = offscreen.render(stage, ("depth",)).arrays["depth"]
    turned = stage.with_camera(orbit_cameras(stage.camera, 2, 30.0)[1])
    assert not np.array_equal(offscreen.render(turned, ("depth",)).arrays["depth"], depth)
    later = stage.at(stage.pose[1] + 0.5)
    assert later.pose != stage.pose and later.camera == stage.camera
    assert not np.array_equal(offscreen.render(later, ("depth",)).arrays["depth"], depth)
    assert stage.model.pose_time == later.pose[1]  # the shared model: posed for that frame
    np.testing.assert_array_equal(offscreen.render(stage, ("depth",)).arrays["depth"], depth)
    assert stage.model.pose_time == stage.pose[1]  # ... and back for this one


def test_a_headless_target_holds_the_image_and_frees_its_objects(gl):
    before = count_gl_objects(gl)
    target = HeadlessTarget(gl, (5, 3))
    target.framebuffer.use()
    gl.viewport = (0, 0, 5, 3)
    gl.clear(0.0, 0.0, 0.0)
    gl.scissor = (0, 2, 5, 1)  # GL's top row (row 2 from the bottom) red
    gl.clear(1.0, 0.0, 0.0)
    gl.scissor = None
    image = target.read_image()
    assert image.shape == (3, 5, 3) and image.dtype == np.uint8
    np.testing.assert_array_equal(image[0], [[255, 0, 0]] * 5)  # row 0 is the top
    np.testing.assert_array_equal(image[1:], 0)
    assert count_gl_objects(gl)["texture"] == before["texture"] + 1
    target.release()
    target.release()  # idempotent
    assert count_gl_objects(gl) == before


def test_a_session_changes_only_when_a_whole_set_works(gl):
    with kurv.open(SCENES / "box_corner.toml", ctx=gl, size=SIZE, effect="ssao",
                   report=lambda line: None) as session:
        stage, layer = session.stage, session._layer
        with pytest.raises(KurvError):
            session.set(view="ao", params={"ssao": {"samples": 0}})  # out of range
        with pytest.raises(KurvError):
            session.set(orbit=(30, 10), size=(0, 5))
        assert session.stage is stage and session._layer is layer  # nothing changed
        camera = session.camera
        turned = orbit_cameras(camera, 2, 20.0)[1]
        shot = session.shot(camera=turned)
        assert shot.camera == turned and session.camera == camera  # this frame's only
        session.set(view="ao", params={"ssao": {"samples": 8}})
        assert session.config.settings.view == "ao" and session.config.of("ssao").samples == 8
        assert session.camera == camera  # the camera layer stays
