"""`kurv demo` from the command line: option checks, no display, and real windows under Xvfb.

The Xvfb tests start their own X server on a display number it picks itself (``-displayfd``)
and stop it afterwards; they are skipped where Xvfb is not installed (CI installs ``xvfb``).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
from paths import REPO, SCENES
from PIL import Image
from refusal import refused

from kurv.tools.cli import main
from kurv.tools.demo.panel import PANEL_WIDTH

pytestmark = [pytest.mark.gl, pytest.mark.slow]

SCENE = SCENES / "box_corner.toml"
PANEL = (slice(0, 330), slice(0, 330))  # rows, columns the panel covers in a 480x360 window


def _no_display(monkeypatch):
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.delenv("MODERNGL_WINDOW", raising=False)


def test_without_a_display_it_says_what_to_do(monkeypatch, capsys):
    _no_display(monkeypatch)
    refused(main(["demo", str(SCENE)]), capsys.readouterr().err, "DISPLAY", "kurv render",
            "Xvfb")


def test_an_unreachable_display_is_one_line(monkeypatch, capsys):
    monkeypatch.setenv("DISPLAY", ":64999")  # no X server there
    monkeypatch.delenv("MODERNGL_WINDOW", raising=False)
    refused(main(["demo", str(SCENE), "--frames", "1"]), capsys.readouterr().err,
            "cannot open a glfw window on display ':64999'", "kurv render")


@pytest.mark.parametrize("args, names", [
    (["--frames", "0"], "--frames"),
    (["--screenshot", "shot.jpg"], "--screenshot"),
    (["--effect", "nope"], "--effect"),
    (["--set", "composite.ambient=-1"], "--set"),
    (["--size", "0x10"], "--size"),
])
def test_bad_options_fail_before_a_window_opens(monkeypatch, capsys, args, names):
    _no_display(monkeypatch)  # a bad option must be reported first, display or not
    refused(main(["demo", str(SCENE), *args]), capsys.readouterr().err, names)


def test_headless_window_renders_scripted_runs_with_set(tmp_path, capsys):
    # No display needed: the headless window renders through EGL (CI screenshots, tests).
    means = {}
    for ambient in (0.1, 1.2):
        path = tmp_path / f"ambient-{ambient}.png"
        assert main(["demo", str(SCENE), "--window", "headless", "--no-ui", "--size", "160x120",
                     "--frames", "2", "--screenshot", str(path),
                     "--set", f"composite.ambient={ambient}"]) == 0
        image = np.asarray(Image.open(path).convert("RGB"))
        assert image.shape == (120, 160, 3)
        assert f"wrote {path}" in capsys.readouterr().out.splitlines()  # says what it wrote
        means[ambient] = image.mean()
    assert means[1.2] > means[0.1] + 30  # --set reached the composite pass
    status = main(["demo", str(SCENE), "--window", "headless"])  # it could never be closed
    refused(status, capsys.readouterr().err, "--frames")


def test_a_broken_scene_file_fails_before_a_window_opens(tmp_path, capsys):
    broken = tmp_path / "broken.toml"
    broken.write_text("model = 3\n")
    status = main(["demo", str(broken), "--window", "headless", "--frames", "1"])
    refused(status, capsys.readouterr().err, broken, "'model' must be a non-empty string")


# -- under Xvfb -------------------------------------------------------------------------------


def _kurv(display: str, *args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {**os.environ, "DISPLAY": display}
    env.pop("MODERNGL_WINDOW", None)
    return subprocess.run([sys.executable, "-m", "kurv.tools.cli", *args], cwd=REPO, env=env,
                          capture_output=True, text=True, timeout=timeout)


def test_scripted_screenshot_shows_the_scene_and_the_panel(xvfb, tmp_path):
    shots = {}
    for name, extra in (("ui", []), ("no_ui", ["--no-ui"])):
        path = tmp_path / f"{name}.png"
        run = _kurv(xvfb, "demo", str(SCENE), "--size", "480x360", "--frames", "30",
                    "--screenshot", str(path), "--no-vsync", *extra)
        assert run.returncode == 0, run.stderr
        assert f"wrote {path}" in run.stdout.splitlines()
        shots[name] = np.asarray(Image.open(path).convert("RGB")).astype(int)
    ui, plain = shots["ui"], shots["no_ui"]
    assert ui.shape == plain.shape == (360, 480, 3)
    # 480 pixels leave less than MIN_VIEWPORT_WIDTH beside the docked panel (330): the view
    # takes the whole window and the panel lies over it (tests/test_ui.py checks the docking).
    # The scene: lit walls (light) against the background, not a black or flat image.
    assert plain.mean() > 60 and plain.std() > 15
    right = (slice(0, 360), slice(350, 480))  # beyond the panel: the same scene
    assert np.abs(ui[right] - plain[right]).mean() < 1.0
    # The panel (dark, with text) covers its region in one shot only.
    assert np.abs(ui[PANEL] - plain[PANEL]).mean() > 40
    assert ui[PANEL].mean() < plain[PANEL].mean() - 40


RESIZE_SCRIPT = textwrap.dedent("""
    import json, sys, time
    from pathlib import Path

    import glfw
    from kurv.tools.demo.app import open_demo
    from kurv.tools.demo.options import DemoOptions

    app = open_demo(DemoOptions(scene=sys.argv[1], size=(320, 240), vsync=False,
                                shot_dir=Path(sys.argv[2])))
    window = app.wnd._window  # the GLFW window handle

    def frame():
        glfw.poll_events()
        app.wnd.render(0.0, 1 / 60)
        app.wnd.swap_buffers()

    def resize(w, h):
        glfw.set_window_size(window, w, h)
        for _ in range(100):  # the X server reports the new size a little later
            frame()
            if app.size == (w, h):
                return
            time.sleep(0.005)

    frame()
    rendered = app.frames
    app.wnd.resize(0, 0)  # what minimising reports on some platforms
    app.on_iconify(True)
    for _ in range(3):
        frame()
    skipped = app.frames == rendered
    app.on_iconify(False)
    resize(400, 300)
    restored = app.read_image().shape
    for i in range(50):  # a burst: one resize per frame
        glfw.set_window_size(window, 200 + 9 * i, 150 + 6 * i)
        frame()
    resize(200 + 9 * 49, 150 + 6 * 49)
    frame()
    app.session.request_screenshot()  # the P key: the next frame, read back, without the panel
    frame()
    frame()
    final = app.read_image()
    beyond = final[:, 330:].reshape(-1, 3)  # outside the first 320 x 240: drawn there too
    print(json.dumps({"skipped": skipped, "restored": restored, "final": final.shape,
                      "beyond_std": float(beyond.std()), "errors": app.gl_errors,
                      "ctx_error": app.ctx.error}))
    app.wnd.close()
    app.wnd.destroy()
""")


def test_minimise_resizes_and_a_screenshot_in_a_real_window(xvfb, tmp_path):
    env = {**os.environ, "DISPLAY": xvfb}
    run = subprocess.run([sys.executable, "-c", RESIZE_SCRIPT, str(SCENE), str(tmp_path)],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=120)
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout.strip().splitlines()[-1])
    assert result["skipped"] is True
    assert result["restored"] == [300, 400, 3]
    assert result["final"] == [150 + 6 * 49, 200 + 9 * 49, 3]
    assert result["beyond_std"] > 10  # the scene, not an unwritten (flat) area
    assert result["errors"] == [] and result["ctx_error"] == "GL_NO_ERROR"
    shot = np.asarray(Image.open(tmp_path / "box_corner-001.png"))
    assert shot.shape == (150 + 6 * 49, 200 + 9 * 49 - PANEL_WIDTH, 3)  # the view beside the panel
    assert (tmp_path / "box_corner-001.toml").is_file()
