"""The demo at sizes no frame fits and after a GL error inside a frame (a real window under
Xvfb): `kurv demo --size` is refused before a window opens, a refused resize keeps the last
good size and says so in the panel, and a GL error inside a frame costs that frame only."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import pytest
from paths import REPO, SCENES
from refusal import refused

from kurv.tools.cli import main

pytestmark = [pytest.mark.gl]

SCENE = SCENES / "box_corner.toml"

# Opens the demo at 320x240 in a GLFW window (no panel: the view is the whole window; the
# panel's message is the session's `error`), resizes it to sizes no frame fits, back, and
# breaks one frame with a texture wider than GL_MAX_TEXTURE_SIZE (a real GL error).
SCRIPT = textwrap.dedent("""
    import json, sys, time
    from pathlib import Path

    import glfw
    import numpy as np
    from kurv.engine.render.limits import driver_limits
    from kurv.tools.demo.app import open_demo
    from kurv.tools.demo.options import DemoOptions

    app = open_demo(DemoOptions(scene=sys.argv[1], size=(320, 240), vsync=False, ui=False,
                                effect="curvature_ao",  # 54 bytes a pixel: 6000x6000 is 1.9 GB
                                shot_dir=Path(sys.argv[2])))  # the view: the whole window
    window = app.wnd._window
    side = driver_limits(app.ctx)["texture"]

    def frame():
        glfw.poll_events()
        app.wnd.render(0.0, 1 / 60)
        app.wnd.swap_buffers()

    def resize(w, h):
        glfw.set_window_size(window, w, h)
        for _ in range(60):  # the X server reports the new size a little later
            frame()
            if tuple(app.wnd.buffer_size) == (w, h):
                break
            time.sleep(0.005)
        frame()

    def view():
        return app.read_image()

    frame()
    before = view()
    refusals = []
    for w, h in [(6000, 6000), (side + 1, 100)]:  # past MAX_FRAME_BYTES; past the driver
        resize(w, h)
        refusals.append([list(app.size), app.session.error])
    resize(320, 240)
    app.session.error = None
    back = np.array_equal(view(), before)

    pool = app.session.renderer.pool
    acquire = pool.acquire
    def refused_by_the_driver(*args, **kwargs):
        pool.acquire = acquire
        return app.ctx.texture((side + 1, 1), 4)  # GL_INVALID_VALUE: moderngl.Error
    pool.acquire = refused_by_the_driver
    frame()
    broken = {"frame_errors": app.frame_errors, "panel": app.session.error}
    frame()
    frame()
    print(json.dumps({"refusals": refusals, "back": back, "broken": broken,
                      "after": np.array_equal(view(), before), "errors": app.gl_errors,
                      "ctx_error": app.ctx.error, "frames": app.frames}))
""")


def test_a_demo_size_no_frame_fits_is_refused_before_a_window_opens(capsys):
    status = main(["demo", str(SCENE), "--window", "headless", "--frames", "1", "--size",
                   "16384x16384"])
    refused(status, capsys.readouterr().err, "--size", "MAX_FRAME_BYTES")


@pytest.mark.slow
def test_refused_resizes_and_a_gl_error_in_a_frame_leave_the_demo_working(xvfb, tmp_path):
    env = {**os.environ, "DISPLAY": xvfb}
    env.pop("MODERNGL_WINDOW", None)
    run = subprocess.run([sys.executable, "-c", SCRIPT, str(SCENE), str(tmp_path)], cwd=REPO,
                         env=env, capture_output=True, text=True, timeout=180)
    assert run.returncode == 0, run.stderr
    result = json.loads(run.stdout.strip().splitlines()[-1])
    (size1, panel1), (size2, panel2) = result["refusals"]
    assert size1 == size2 == [320, 240]  # the last good size kept
    assert "window size 6000x6000 refused" in panel1 and "MAX_FRAME_BYTES" in panel1
    assert "the view stays 320x240" in panel1
    assert "larger than this OpenGL driver allows" in panel2
    assert result["back"]  # the same view as before, in the same context
    assert len(result["broken"]["frame_errors"]) == 1
    assert "OpenGL error in a frame" in result["broken"]["panel"]
    assert result["after"]  # the frames after the error render as before it
    assert result["errors"] == [] and result["ctx_error"] == "GL_NO_ERROR"
