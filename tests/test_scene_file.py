"""Scene files: every key, checking, camera resolution and writing back."""

from __future__ import annotations

import numpy as np
import pytest
from paths import SCENES

from kurv.effects import default_config
from kurv.engine.errors import SceneError
from kurv.engine.scene.camera import Camera
from kurv.engine.scene.loader import load_model
from kurv.engine.scene.scene_file import SceneFile


def write(tmp_path, text, name="scene.toml"):
    (tmp_path / "m.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    path = tmp_path / name
    path.write_text(text)
    return path


def test_all_documented_keys(tmp_path):
    path = write(tmp_path, """
model = "m.obj"
size = [320, 200]
effect = "none"
view = "normal"
output = "out/pic.png"
[camera]
eye = [0.0, 0.5, 2.0]
target = [0.0, 0.2, 0.0]
up = [0.0, 1.0, 0.0]
fov = 30
near = 0.05
far = 50.0
[params.composite]
ambient = 0.3
""")
    s = SceneFile.load(path, default_config())
    assert s.model == tmp_path / "m.obj" and s.size == (320, 200)
    assert s.config.settings.view == "normal"
    assert s.output == tmp_path / "out" / "pic.png"
    cam = s.resolve_camera(load_model(s.model), 1.6)
    assert cam == Camera(eye=(0.0, 0.5, 2.0), target=(0.0, 0.2, 0.0), fov=30.0, near=0.05,
                         far=50.0)
    assert s.config.of("composite").ambient == 0.3
    assert s.config.of("blur") == type(s.config.of("blur"))()  # defaults


def test_near_and_far_default_to_the_model_bounds(tmp_path):
    s = SceneFile.load(write(tmp_path, 'model = "m.obj"\n[camera]\neye = [0, 0, 5]\n'
                             'target = [0, 0, 0]\n'), default_config())
    cam = s.resolve_camera(load_model(s.model), 1.0)
    assert 0 < cam.near < 5 - 1e-3 and cam.far > np.hypot(5, 1.0)


def test_fit_frames_every_vertex(tmp_path):
    model = load_model(SCENES / "assets" / "dragon" / "dragon.glb")
    s = SceneFile.load(write(tmp_path, 'model = "m.obj"\n[camera]\nfit = true\nfov = 35\n'
                             'direction = [1, 0.3, 0.5]\n'), default_config())
    cam = s.resolve_camera(model, 4 / 3)
    pts = np.concatenate([b.vertices[:, :3] for b in model.batches])
    view, proj = np.array(cam.view_matrix()), np.array(cam.projection(4 / 3))  # row-major
    clip = np.c_[pts, np.ones(len(pts))] @ view.T @ proj.T
    ndc = clip[:, :3] / clip[:, 3:]
    assert np.abs(ndc[:, :2]).max() <= 1.0  # inside the frame
    assert np.abs(ndc[:, :2]).max() > 0.85  # and tight
    assert np.all(np.abs(ndc[:, 2]) < 1)  # between near and far


@pytest.mark.parametrize("text, message", [
    ('model = "m.obj"\nsize = [10, 10\n', "TOML syntax error"),
    ('model = "m.obj"\ncolour = 1\n', "unknown key 'colour'"),
    ('size = [10, 10]\n', "missing key 'model'"),
    ('model = "nope.glb"\n', "model 'nope.glb' not found"),
    ('model = "m.obj"\nsize = [10.5, 10]\n', "size: expected an integer, got 10.5"),
    ('model = "m.obj"\nsize = [0, 10]\n', "out of range"),
    ('model = "m.obj"\nsize = [16385, 10]\n', "out of range"),
    ('model = "m.obj"\neffect = "rtx"\n', "effect: 'rtx' is not one of none, curvature_ao"),
    ('model = "m.obj"\nview = "wire"\n', "view: 'wire' is not one of composite, ao"),
    ('model = "m.obj"\noutput = "x.jpg"\n', "must be a .png"),
    ('model = "m.obj"\n[camera]\neye = [0, 0, 1]\n', "camera needs 'target'"),
    ('model = "m.obj"\n[camera]\nfit = true\neye = [0, 0, 1]\n', "cannot be combined"),
    ('model = "m.obj"\n[camera]\neye = [0, 0, 1]\ntarget = [0, 0, 1]\n', "same point"),
    ('model = "m.obj"\n[camera]\neye = [0,1,0]\ntarget = [0,0,0]\nup = [0,1,0]\n', "parallel"),
    ('model = "m.obj"\n[camera]\nfov = 200\nfit = true\n', "camera.fov: 200 is out of range"),
    ('model = "m.obj"\n[params.composite]\nambient = "lots"\n', "expected a number"),
    ('model = "m.obj"\n[params.nope]\nx = 1\n', "unknown effect 'params.nope'"),
])
def test_bad_scene_files_name_the_file_and_the_problem(tmp_path, text, message):
    path = write(tmp_path, text)
    with pytest.raises(SceneError, match=message) as err:
        SceneFile.load(path, default_config())
    assert str(err.value).startswith(str(path))
    assert "\n" not in str(err.value)


def test_written_scene_reads_back_the_same(tmp_path):
    s = SceneFile.load(write(tmp_path, 'model = "m.obj"\nview = "depth"\n'
                             '[params.composite]\nkey = 0.25\n'), default_config())
    cam = Camera(eye=(1.0, 2.0, 3.0), target=(0.0, 0.0, 0.0), fov=50.0, near=0.1, far=9.0)
    again = write(tmp_path, s.to_toml(camera=cam), "again.toml")
    t = SceneFile.load(again, default_config())
    assert t.config.settings.view == "depth" and t.config.of("composite").key == 0.25
    assert t.resolve_camera(load_model(t.model), 1.0) == cam


def test_every_shipped_scene_file_loads():
    files = sorted(SCENES.glob("*.toml"))
    assert len(files) >= 12
    for path in files:
        SceneFile.load(path, default_config())
