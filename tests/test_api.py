"""The Python API (kurv.open, Session, Image): the same images, arrays, checks and one-line errors
as the `kurv` command, GL resources released, and `import kurv` light."""

from __future__ import annotations

import io
import json
import re
import subprocess
import sys

import numpy as np
import pytest
from gl_objects import count_gl_objects
from paths import REPO, SCENES
from PIL import Image

import kurv
from kurv.engine.render.context import create_headless_context
from kurv.tools.cli import main

SMALL = "160x120"


def test_import_kurv_loads_nothing_heavy():
    code = ("import sys, kurv\nassert callable(kurv.open)\n"
            "print(' '.join(m for m in ('numpy', 'moderngl', 'kurv.tools.api', 'kurv.engine')"
            " if m in sys.modules))")
    before = subprocess.run([sys.executable, "-c", code.replace("assert callable(kurv.open)\n",
                                                                "")],
                            capture_output=True, text=True, check=True).stdout.split()
    assert before == []  # importing kurv alone
    after = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           check=True).stdout.split()
    assert "kurv.tools.api" in after  # the API comes on first use


def test_the_default_scene_renders_to_the_array_kurv_render_writes(tmp_path, capsys, gl):
    ao_path, png = tmp_path / "ao.npy", tmp_path / "default.png"
    assert main(["render", "--size", SMALL, "--aov", f"ao={ao_path}", "-o", str(png)]) == 0
    capsys.readouterr()
    with kurv.open(size=(160, 120), ctx=gl) as scene:
        ao = scene.render("ao")
        image = scene.render()
    np.testing.assert_array_equal(ao, np.load(ao_path))
    assert ao.dtype == np.float32 and ao.shape == (120, 160) and ao.max() > 0.1
    np.testing.assert_array_equal(np.asarray(image), np.asarray(Image.open(png)))


def test_every_aov_and_the_image(gl):
    with kurv.open(SCENES / "plane.toml", size=(64, 48), ctx=gl) as scene:
        shot = scene.shot("depth", "normal", "albedo", "curvature", "ao_raw", "ao")
        assert shot.arrays["depth"] == pytest.approx(2.0, rel=1e-3)  # the plane at distance 2
        np.testing.assert_allclose(shot.arrays["normal"], np.broadcast_to([0, 0, 1], (48, 64, 3)),
                                   atol=1e-3)
        assert shot.arrays["curvature"].shape == (48, 64, 2) and shot.arrays["ao"].max() == 0
        image = shot.image
        assert image.array.dtype == np.uint8 and image.array.shape == (48, 64, 3)
        assert image.size == (64, 48)
        decoded = np.asarray(Image.open(io.BytesIO(image._repr_png_())))
        np.testing.assert_array_equal(decoded, image.array)
        assert shot.camera.eye == (0.0, 0.0, 2.0) and shot.effect == "none"


@pytest.mark.parametrize("cli, api", [
    (["--set", "ssao.samples=999", "--effect", "ssao"],
     {"effect": "ssao", "params": {"ssao": {"samples": 999}}}),
    (["--effect", "rtx"], {"effect": "rtx"}),
    (["--radius", "-1"], {"radius": -1}),
    (["--set", "hbao.steps=2"], {"params": {"hbao": {"steps": 2}}}),
])
def test_an_error_is_the_clis_one_line(tmp_path, capsys, gl, cli, api):
    png = tmp_path / "p.png"
    assert main(["render", str(SCENES / "plane.toml"), "-o", str(png), *cli]) == 2
    line = capsys.readouterr().err
    assert line.count("\n") == 1 and not png.exists()
    with pytest.raises(kurv.KurvError) as raised:
        with kurv.open(SCENES / "plane.toml", ctx=gl, **api) as scene:
            scene.render()
    # The same message; the CLI adds the option it came from ("--set: ", "--effect: ").
    cli_message = re.sub(r"^kurv: (--[a-z-]+: )?", "", line.strip())
    assert raised.value.message.removeprefix(api and next(iter(api)) + ": ") == cli_message


def test_a_bad_scene_file_is_the_same_line(tmp_path, capsys, gl):
    bad = tmp_path / "bad.toml"
    bad.write_text('model = "m.glb"\nsize = [10, 10\n')
    assert main(["render", str(bad)]) == 2
    line = capsys.readouterr().err
    with pytest.raises(kurv.KurvError) as raised:
        kurv.open(bad, ctx=gl)
    assert line == f"kurv: {raised.value}\n"


def test_set_keeps_the_session_as_it_was_when_a_value_is_wrong(gl):
    with kurv.open(SCENES / "plane.toml", ctx=gl, size=(32, 24)) as scene:
        before = scene.config
        with pytest.raises(kurv.KurvError):
            scene.set(effect="ssao", params={"ssao": {"samples": 1}})
        assert scene.config == before and scene.config.settings.effect == "none"


def test_the_camera_options_of_the_api(gl):
    with kurv.open(SCENES / "plane.toml", ctx=gl, size=(64, 48)) as scene:
        scene.set(camera={"eye": (0, 0, 5), "target": (0, 0, 0)})
        assert scene.camera.eye == (0.0, 0.0, 5.0) and scene.render("depth")[24, 32] == \
            pytest.approx(5.0, rel=1e-3)
        scene.set(orbit=(90, 0))
        eye = np.asarray(scene.camera.eye)
        assert eye[0] > 1 and abs(eye[1]) < 1e-6 and abs(eye[2]) < 1e-6  # from +x
        scene.set(camera=scene.camera)  # a Camera, as it is
        assert scene.camera.eye == tuple(eye)


def test_profile_and_compare(tmp_path, gl, monkeypatch):
    monkeypatch.setenv("KURV_CACHE_DIR", str(tmp_path / "cache"))
    with kurv.open(SCENES / "box_corner.toml", ctx=gl, size=(64, 48)) as scene:
        before = scene.render("ao")
        profile = scene.profile(["hbao", "ssao"], frames=2, warmup=0, timer="fenced")
        assert list(profile.report["effects"]) == ["none", "hbao", "ssao"]
        assert all(e["frame_ms"] > 0 for e in profile.report["effects"].values())
        assert profile.report["effects"]["hbao"]["params"]["radius"] == scene.radius
        json.dumps(profile.report)  # the JSON document
        result = scene.compare("hbao,ssao", spp=4, workers=1)
        assert set(result.scores) == {"hbao", "ssao"}
        assert result.to_json()["radius"] == scene.radius
        np.testing.assert_array_equal(scene.render("ao"), before)  # the session is as it was
        with pytest.raises(kurv.KurvError, match="not running"):
            scene.set(params={"curvature_ao": {"mode": "paper"}}).compare("hbao", spp=4)


def test_a_session_frees_every_gl_object_it_made():
    ctx = create_headless_context()
    try:
        ctx.__enter__()
        empty = count_gl_objects(ctx)
        with kurv.open(SCENES / "box_corner.toml", ctx=ctx, size=(64, 48), effect="ssao") as s:
            s.render("ao")
            s.turntable(2)
            s.profile(["hbao"], frames=1, warmup=0, timer="fenced")
            assert count_gl_objects(ctx)["texture"] > empty["texture"]
        ctx.__enter__()
        assert count_gl_objects(ctx) == empty
        assert s.closed
        with pytest.raises(kurv.KurvError, match="closed"):
            s.render()
    finally:
        ctx.release()


def test_the_readme_example_runs(tmp_path):
    # The notebook-style example of the README, as written there, in a folder of its own.
    readme = (REPO / "README.md").read_text()
    code = re.search(r'python -c "\n(.*?)\n"\n', readme, re.S).group(1)
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert (tmp_path / "dragon-ssao.png").exists()
    assert "(480, 640)" in done.stdout
