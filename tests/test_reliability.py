"""Hostile input outside the model loader: one line, exit status 2, bounded work.

See docs/reliability.md. Each test builds the hostile file or command line itself and runs
`kurv` as a real process (where memory, time or signals are the point) or in-process.
"""

from __future__ import annotations

import signal
import subprocess
import sys
import time

import pytest
from child_memory import run_kurv
from paths import REPO, SCENES
from PIL import Image

from kurv.tools.cli import INTERNAL_ERROR, main

PLANE = SCENES / "assets" / "analytic" / "plane.glb"




def _kurv(*args, timeout=120, **kwargs):
    """`kurv` in a fresh process: (completed process, its own peak resident MiB)."""
    proc, peak, _ = run_kurv(*args, timeout=timeout, **kwargs)
    return proc, peak


def _one_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("kurv: "), err
    return lines[0]


def _scene(tmp_path, text, name="scene.toml"):
    path = tmp_path / name
    path.write_text(f'model = "{PLANE}"\n' + text)
    return path


def _run(capsys, *args):
    status = main([str(a) for a in args])
    return status, capsys.readouterr()


@pytest.mark.parametrize("camera", [
    "eye = [1, 2, 3]\ntarget = [1, 2, 3]",  # eye equal to target
    "eye = [0, 5, 0]\ntarget = [0, 0, 0]\nup = [0, -2, 0]",  # up along the view
    "eye = [0, 0, 2]\ntarget = [0, 0, 0]\nup = [0, 0, 0]",  # no up at all
    "eye = [1e308, 0, 2]\ntarget = [-1e308, 0, 0]",  # overflows
    "eye = [1e30, 1e30, 1e30]\ntarget = [0, 0, 0]",  # beyond float32's matrices
    "eye = [3e38, 0, 0]\ntarget = [0, 0, 0]\nnear = 1.0\nfar = 3.1e38",
    "eye = [0, 0, 2]\ntarget = [0, 0, 0]\nnear = 1.0\nfar = 1.0000000001",  # no depth range
    "eye = [0, 0, nan]\ntarget = [0, 0, 0]",
    "fit = true\ndirection = [0, 0, 0]",
    "fit = true\ndirection = [1e-300, 0, 0]",
    "fit = true\ndirection = [0, 1, 0]\nup = [0, 3, 0]",
])
def test_degenerate_cameras_are_one_line(tmp_path, capsys, gl_context, camera):
    path = _scene(tmp_path, f"[camera]\n{camera}\n")
    out = tmp_path / "out.png"
    status, io = _run(capsys, "render", path, "-o", out, "--size", "16x12")
    line = _one_line(io.err)
    assert status == 2 and str(path) in line and "camera" in line, io.err
    assert not out.exists()


def test_a_camera_that_sees_nothing_warns_in_one_line(tmp_path, capsys, gl_context):
    path = _scene(tmp_path, "[camera]\neye = [0, 0, 2]\ntarget = [0, 0, 5]\n")  # looks away
    out = tmp_path / "out.png"
    status, io = _run(capsys, "render", path, "-o", out, "--size", "16x12")
    line = _one_line(io.err)
    assert status == 0 and line.startswith("kurv: warning: ") and "sees none" in line
    assert Image.open(out).size == (16, 12)


@pytest.mark.parametrize("text, message", [
    ("x = " + "[" * 50_000 + "]" * 50_000 + "\n", "nested too deeply"),
    ("x = " + "{a = " * 3000 + "1" + "}" * 3000 + "\n", "nested too deeply"),
    ("x = " + "9" * 5000 + "\n", "TOML syntax error"),
    ("[camera]\neye = [0, 0, 2]\ntarget = [0, 0, 0]\nfov = " + "9" * 400 + "\n", "out of range"),
    ("# " + "c" * (1 << 20) + "\n", "at most 1048576"),
    ('output = "nul\\u0000.png"\n', "not a usable file name"),
    ('effect = "' + "\\u001b[31m\\n" * 3 + "x" * 100_000 + '"\n', "is not one of"),
])
def test_hostile_scene_files_are_one_line(tmp_path, capsys, gl_context, text, message):
    path = _scene(tmp_path, text)
    status, io = _run(capsys, "render", path, "-o", tmp_path / "out.png")
    line = _one_line(io.err)
    assert status == 2 and str(path) in line and message in line, line[:300]
    assert "\x1b" not in line and len(line) <= 500


@pytest.mark.parametrize("args, names", [
    (["--size", "-64x48"], "--size"),  # argparse takes -64x48 for an option
    (["--effect"], "--effect"),
    (["--size", "64x48", "--bogus"], "--bogus"),
])
def test_command_line_mistakes_are_one_line(tmp_path, capsys, args, names):
    with pytest.raises(SystemExit) as exit_:
        main(["render", str(PLANE), *args])
    line = _one_line(capsys.readouterr().err)
    assert exit_.value.code == 2 and names in line


def test_a_huge_size_is_refused_before_anything_is_allocated(tmp_path):
    # 16384x8192 is a size the format accepts; its frame needs gigabytes.
    start = time.monotonic()
    proc, peak = _kurv("render", PLANE, "--size", "16384x8192", "-o", tmp_path / "x.png")
    line = _one_line(proc.stderr)
    assert proc.returncode == 2 and "MiB of GPU memory" in line and "--size" in line
    assert time.monotonic() - start < 30 and peak < 600  # imports included (about 200 MiB)
    assert not list(tmp_path.iterdir())


def test_the_driver_limits_are_checked(gl_context):
    from kurv.engine.errors import ParamError, SceneError
    from kurv.engine.render.limits import check_frame_size, check_texture_size, driver_limits

    limits = driver_limits(gl_context)
    assert limits["texture"] >= 1024 and limits["viewport_width"] >= 1024
    check_frame_size(gl_context, (limits["texture"], 1))
    with pytest.raises(ParamError, match="GL_MAX_TEXTURE_SIZE"):
        check_frame_size(gl_context, (limits["texture"] + 1, 1))
    with pytest.raises(SceneError, match="GL_MAX_TEXTURE_SIZE"):
        check_texture_size(gl_context, (16, limits["texture"] + 1), "m.glb")


def test_sigterm_during_a_render_leaves_no_temporary_file(tmp_path):
    # A render slow enough to be caught mid-way (the reference at many rays per pixel): the
    # handler unwinds (exit status 143, not death by the signal), so the `finally` blocks that
    # remove temporary outputs run, as they do for Ctrl-C.
    out = tmp_path / "out.png"
    proc = subprocess.Popen([sys.executable, "-m", "kurv.tools.cli", "render",
                             str(SCENES / "sphere_inside.toml"), "-o", str(out), "--size",
                             "256x192", "--aov", f"reference={tmp_path / 'r.npy'}",
                             "--reference-spp", "65535"], cwd=REPO, stderr=subprocess.PIPE,
                            text=True)
    time.sleep(8)
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=60)
    assert proc.returncode == 128 + signal.SIGTERM, err
    assert not list(tmp_path.iterdir()), list(tmp_path.iterdir())


def test_an_internal_error_is_one_line_naming_the_file(tmp_path, capsys, monkeypatch,
                                                       gl_context):
    # A bug is simulated by making the scene-file reader fail as a bug would (IndexError).
    from kurv.engine.scene import scene_file

    def broken(cls, path, pipeline):
        return [][1]

    monkeypatch.setattr(scene_file.SceneFile, "load", classmethod(broken))
    path = SCENES / "plane.toml"
    status, io = _run(capsys, "render", path, "-o", tmp_path / "x.png")
    line = _one_line(io.err)
    assert status == INTERNAL_ERROR and str(path) in line and "internal error" in line
    assert "IndexError" in line and "--debug" in line and "Traceback" not in io.err
    status, io = _run(capsys, "render", path, "-o", tmp_path / "x.png", "--debug")
    assert status == INTERNAL_ERROR and "Traceback" in io.err  # --debug shows where


def test_library_warnings_become_one_line(tmp_path, capsys, monkeypatch, gl_context):
    # A numpy RuntimeWarning raised while rendering reaches stderr as one kurv line.
    import numpy as np

    from kurv.tools.commands import render

    original = render._render_one

    def noisy(*args, **kwargs):
        np.float32(1e38) * np.float32(1e38)  # overflow: a RuntimeWarning
        return original(*args, **kwargs)

    monkeypatch.setattr(render, "_render_one", noisy)
    status, io = _run(capsys, "render", SCENES / "plane.toml", "-o", tmp_path / "x.png",
                      "--size", "16x12")
    line = _one_line(io.err)
    assert status == 0 and "library warning" in line and "overflow" in line


def test_the_frame_memory_estimate_counts_the_frame(gl_context):
    from kurv.effects import default_config, pipeline
    from kurv.engine.render.limits import TARGET_BYTES_PER_PIXEL, frame_bytes
    from kurv.engine.render.offscreen import OffscreenRenderer
    from kurv.engine.scene.scene_file import SceneFile

    with OffscreenRenderer(pipeline(), gl_context) as renderer:
        scene = SceneFile.load(SCENES / "plane.toml", default_config())
        stage = renderer.stage(scene, size=(64, 48))
        graph = renderer.renderer.declare(None, (64, 48), stage.camera, stage.config)
        renderer.render(stage)
        estimate = frame_bytes(graph)
        # At least what the pool allocated for the frame, plus the output target.
        assert estimate >= renderer.renderer.pool.allocated_bytes + 4 * 64 * 48
        assert estimate <= 200 * 64 * 48 + TARGET_BYTES_PER_PIXEL * 64 * 48


def test_an_os_error_in_a_model_path_is_one_line(tmp_path, capsys, gl_context):
    path = tmp_path / "long.toml"
    path.write_text(f'model = "{"m" * 5000}.glb"\n')  # longer than a file name may be
    status, io = _run(capsys, "render", path, "-o", tmp_path / "x.png")
    line = _one_line(io.err)
    assert status == 2 and "not found" in line and "characters)" in line



@pytest.mark.parametrize("output", ["/tmp/kurv-owned.png", "../outside.png", "a/../../b.png",
                                    "link/x.png"])
def test_a_scene_file_writes_only_inside_its_folder(tmp_path, capsys, gl_context, output):
    folder = tmp_path / "scene"
    folder.mkdir()
    (folder / "link").symlink_to(tmp_path)  # a link leading out counts as outside
    path = _scene(folder, f'output = "{output}"\n')
    status, io = _run(capsys, "render", path, "--size", "8x8")
    line = _one_line(io.err)
    assert status == 2 and "leads outside the scene file's folder" in line
    assert sorted(p.name for p in tmp_path.rglob("*.png")) == []
    # Inside the folder is fine, and the user's own -o may write anywhere.
    inside = _scene(folder, 'output = "sub/inside.png"\n', name="inside.toml")
    status, io = _run(capsys, "render", inside, "--size", "8x8")
    assert status == 0, io.err
    assert (folder / "sub" / "inside.png").exists()
    assert _run(capsys, "render", inside, "--size", "8x8", "-o", tmp_path / "mine.png")[0] == 0
    assert (tmp_path / "mine.png").exists()
