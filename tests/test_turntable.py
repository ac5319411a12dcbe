"""`kurv render --turntable N`: N views one turn around the model, as PNGs or an animated GIF."""

from __future__ import annotations

import math

import numpy as np
import pytest
from paths import SCENES
from PIL import Image

import kurv
from kurv.engine.scene.camera import Camera, turntable_cameras
from kurv.tools.cli import main

CORNER = SCENES / "box_corner.toml"  # eye (7, 6, 8), target (1.5, 1.1, 1.6), up +y


def test_the_cameras_turn_about_the_up_axis_through_the_target():
    start = Camera(eye=(7.0, 6.0, 8.0), target=(1.5, 1.1, 1.6), near=0.1, far=20.0)
    cameras = turntable_cameras(start, 4)
    offsets = [np.subtract(c.eye, c.target) for c in cameras]
    # (5.5, 4.9, 6.4) turned by 90 degrees steps about +y (right-handed: +z goes to +x)
    np.testing.assert_allclose(offsets, [[5.5, 4.9, 6.4], [6.4, 4.9, -5.5], [-5.5, 4.9, -6.4],
                                         [-6.4, 4.9, 5.5]], atol=1e-12)
    assert all(c.target == start.target and c.near == 0.1 and c.far == 20.0 for c in cameras)


def test_fitted_views_keep_one_distance_and_frame_the_model():
    # A long box: seen end-on it needs less distance than from the side; every view gets the
    # largest, so the model keeps its size as it turns and no view crops it.
    points = np.array([[x, y, z] for x in (-4, 4) for y in (-0.5, 0.5) for z in (-1, 1)], float)
    start = Camera.fit(points, 1.0, direction=(0, 0, 1))
    cameras = turntable_cameras(start, 8, points, 1.0)
    distances = [c.distance for c in cameras]
    assert max(distances) - min(distances) < 1e-9 and distances[0] >= start.distance
    for c in cameras:  # every corner inside the frustum
        view, proj = np.array(c.view_matrix()), np.array(c.projection(1.0))
        clip = np.c_[points, np.ones(8)] @ view.T @ proj.T
        assert np.abs(clip[:, :3] / clip[:, 3:]).max() <= 1.0


def test_turntable_writes_n_views_and_the_first_is_the_scenes_view(tmp_path, capsys,
                                                                    gl_context):
    out = tmp_path / "views"
    assert main(["render", str(CORNER), "--turntable", "4", "--size", "64x48",
                 "-o", f"{out}/"]) == 0
    printed = capsys.readouterr().out.splitlines()
    names = [f"box_corner_{i:04d}.png" for i in range(4)]
    assert sorted(p.name for p in out.iterdir()) == names
    assert printed[0] == f"made folder {out}"  # -o named a folder that was not there
    assert printed[1].startswith(f"wrote {out / names[0]} (none: no AO)") and len(printed) == 5
    single = tmp_path / "single.png"
    assert main(["render", str(CORNER), "--size", "64x48", "-o", str(single)]) == 0
    np.testing.assert_array_equal(np.asarray(Image.open(out / names[0])),
                                  np.asarray(Image.open(single)))
    views = [np.asarray(Image.open(out / n)) for n in names]
    assert all(np.abs(views[0].astype(int) - v).mean() > 1 for v in views[1:])  # other views


def test_turntable_as_a_gif(tmp_path, capsys, gl_context):
    gif = tmp_path / "turn.gif"
    assert main(["render", str(CORNER), "--turntable", "6", "--size", "64x48", "-o",
                 str(gif)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {gif} (6 views, none: no AO)")
    with Image.open(gif) as image:
        assert image.n_frames == 6 and image.size == (64, 48)
        assert image.info["loop"] == 0 and image.info["duration"] == 1000  # 6 s a turn


def test_the_api_turntable_is_the_same_views(gl):
    with kurv.open(CORNER, ctx=gl, size=(64, 48)) as scene:
        views = scene.turntable(3)
        first = scene.render()
        assert len(views) == 3 and scene.camera.eye == (7.0, 6.0, 8.0)  # camera put back
        np.testing.assert_array_equal(views[0].array, first.array)
        shots = list(scene.turntable_shots(3))
        angle = math.degrees(math.atan2(*np.subtract(shots[1].camera.eye, shots[1].camera.target)
                                        [[0, 2]]))
        start = math.degrees(math.atan2(5.5, 6.4))
        assert (angle - start) % 360 == pytest.approx(120.0)
        with pytest.raises(kurv.KurvError, match="not a number of views"):
            scene.turntable(0)


@pytest.mark.parametrize("args, message", [
    (["--turntable", "0"], "--turntable: 0 is out of range (1 to 3600 views)"),
    (["--turntable", "3601"], "--turntable: 3601 is out of range (1 to 3600 views)"),
    (["--turntable", "4", "-o", "one.png"], "--turntable: a turntable writes several images"),
    (["--turntable", "4", "--aov", "ao=a.npy"], "--turntable: --aov cannot be combined"),
])
def test_bad_turntables_fail_in_one_line(tmp_path, capsys, gl_context, monkeypatch, args,
                                         message):
    monkeypatch.chdir(tmp_path)
    assert main(["render", str(CORNER), *args]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"kurv: {message}") and err.count("\n") == 1
    assert list(tmp_path.iterdir()) == []  # no output at all


def test_one_gif_holds_one_scene(tmp_path, capsys, gl_context):
    gif = tmp_path / "two.gif"
    assert main(["render", str(CORNER), str(SCENES / "plane.toml"), "--turntable", "2",
                 "-o", str(gif)]) == 2
    assert "one GIF holds one scene" in capsys.readouterr().err
    assert not gif.exists()


def test_a_gif_is_written_frame_by_frame(tmp_path):
    # Each frame is on disk before the next is made: the temporary file grows as frames are
    # taken from the generator, which is what keeps memory at one frame (issue 22, item 3).
    from kurv.engine.output import write_gif

    gif, sizes = tmp_path / "grow.gif", []
    frames = [np.full((24, 32, 3), (40 * i, 255 - 40 * i, 128), np.uint8) for i in range(4)]
    patched = frames[-1].copy()
    patched[5:9, 10:20] = (255, 255, 0)  # only this rectangle changes: the frame is cut to it
    frames += [patched, patched.copy()]  # and then nothing changes

    def taken():
        for frame in frames:
            temps = [p for p in tmp_path.iterdir() if p.name.startswith(".grow.gif.")]
            sizes.append(sum(p.stat().st_size for p in temps))
            yield frame

    assert write_gif(gif, taken(), 100) == 6
    assert sizes[0] == 0 and all(b > a for a, b in zip(sizes, sizes[1:], strict=False))
    with Image.open(gif) as image:
        assert image.n_frames == 6 and image.info["loop"] == 0
        for i, frame in enumerate(frames):
            image.seek(i)
            np.testing.assert_array_equal(np.asarray(image.convert("RGB")), frame)


def test_turntable_as_an_mp4(tmp_path, capsys, gl_context):
    iio = pytest.importorskip("imageio.v2")
    pytest.importorskip("imageio_ffmpeg")
    mp4 = tmp_path / "turn.mp4"
    assert main(["render", str(CORNER), "--turntable", "6", "--size", "65x48", "-o",
                 str(mp4)]) == 0
    assert capsys.readouterr().out.startswith(f"wrote {mp4} (6 views, none: no AO)")
    with iio.get_reader(mp4) as reader:
        frames = list(reader.iter_data())  # list(reader) trusts its len, infinite here
        assert reader.get_meta_data()["fps"] == 1.0  # 6 views in the 6 s of one turn
    assert len(frames) == 6 and frames[0].shape == (48, 66, 3)  # odd width padded, not scaled
    with kurv.open(CORNER, size=(65, 48)) as scene:
        views = [v.array for v in scene.turntable(6)]
    for frame, view in zip(frames, views, strict=True):  # H.264 is lossy: close, not equal
        assert np.abs(frame[:, :65].astype(int) - view[..., :3]).mean() < 6


def test_an_mp4_without_the_video_extra_is_one_line_before_rendering(tmp_path, capsys,
                                                                     monkeypatch):
    import importlib.util

    real = importlib.util.find_spec
    monkeypatch.setattr(importlib.util, "find_spec",
                        lambda name, *a: None if name == "imageio_ffmpeg" else real(name, *a))
    mp4 = tmp_path / "turn.mp4"
    assert main(["render", str(CORNER), "--turntable", "3", "-o", str(mp4)]) == 2
    err = capsys.readouterr().err
    assert err == ("kurv: -o: writing MP4 needs imageio-ffmpeg, the optional video extra: "
                   "pip install 'kurv[video]'\n")
    assert list(tmp_path.iterdir()) == []
