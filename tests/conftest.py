"""Shared fixtures: one headless GL context per session and an offscreen renderer on it.

GL tests are skipped (not failed) when no OpenGL context can be made; CI installs Mesa so
they run there. Each GL test checks that it left no GL error behind. Renderers make their own
context current whenever they work (engine/render/offscreen.py), so no test re-selects one.

Markers: ``gl`` (needs an OpenGL context: every test using these fixtures gets it, and the
modules that run `kurv` commands declare it) and ``slow`` (a few seconds or more: the demo
window, the profiler's calibration, end-to-end profiling, the soaks and the fuzz campaign).

``pytest -q`` runs the fast suite: slow tests are left out unless ``--slow`` is given (CI,
.ci/run) or a ``-m`` expression chooses the tests (``-m slow``, ``-m fuzz``: that expression
alone decides), and a test named by its id (``tests/test_soak.py::test_...``) runs either way.
``pytest -m "not gl"`` is what runs without any OpenGL.
"""

from __future__ import annotations

import os
import shutil
import subprocess
from pathlib import Path

import pytest
from paths import SCENES

GL_FIXTURES = {"gl_context", "gl", "offscreen", "render"}
SLOW_FIXTURES = {"demo", "fresh"}  # a demo window (tests/test_ui.py)


def pytest_addoption(parser):
    parser.addoption("--slow", action="store_true",
                     help="also run the slow tests (demo windows, soaks, the fuzz campaign: "
                     "about 20 minutes); without it and without -m, pytest runs the fast suite")


def pytest_collection_modifyitems(config, items):
    """Mark every test that uses a GL fixture with ``gl``, a demo window with ``slow``; leave
    the slow ones out unless ``--slow`` or a ``-m`` expression asks for them."""
    for item in items:
        fixtures = set(getattr(item, "fixturenames", ()))
        if GL_FIXTURES & fixtures:
            item.add_marker(pytest.mark.gl)
        if SLOW_FIXTURES & fixtures:
            item.add_marker(pytest.mark.slow)
    if config.getoption("--slow") or config.getoption("markexpr") or any(
            "::" in arg for arg in config.args):  # a test named by its id runs, slow or not
        return
    slow = [item for item in items if item.get_closest_marker("slow")]
    if slow:
        config.hook.pytest_deselected(items=slow)
        items[:] = [item for item in items if not item.get_closest_marker("slow")]


@pytest.fixture(scope="session")
def gl_context():
    """The session's headless moderngl context (EGL), current when handed out."""
    from kurv.engine.errors import ContextError
    from kurv.engine.render.context import create_headless_context

    try:
        ctx = create_headless_context()
    except ContextError as err:
        pytest.skip(f"no OpenGL context: {err}")
    yield ctx
    ctx.release()


@pytest.fixture(scope="session")
def offscreen(gl_context):
    """An OffscreenRenderer on the session context (shared model cache and shaders)."""
    from kurv.effects import pipeline
    from kurv.engine.render.offscreen import OffscreenRenderer

    renderer = OffscreenRenderer(pipeline(), gl_context)
    yield renderer
    renderer.close()


@pytest.fixture
def gl(gl_context):
    """The context, current, with a check that the test leaves no GL error."""
    gl_context.__enter__()  # another test's renderer may have made its own context current
    gl_context.error  # clear anything left over  # noqa: B018
    yield gl_context
    gl_context.__enter__()
    assert gl_context.error == "GL_NO_ERROR"


@pytest.fixture
def render(offscreen, gl):
    """render(scene, exports=(), **stage) -> RenderResult, on the shared renderer (`stage`: what
    `OffscreenRenderer.stage` takes)."""
    from kurv.effects import default_config
    from kurv.engine.scene.scene_file import SceneFile

    def _render(scene, exports=(), **kwargs):
        if not isinstance(scene, SceneFile):
            path = Path(scene)
            scene = SceneFile.load(path if path.is_absolute() else SCENES / path, default_config())
        return offscreen.render(offscreen.stage(scene, **kwargs), exports)

    return _render


@pytest.fixture(scope="session")
def xvfb():
    """A private X server for the window tests (skipped without Xvfb); yields its DISPLAY."""
    exe = shutil.which("Xvfb")
    if exe is None:
        pytest.skip("Xvfb is not installed (apt-get install xvfb)")
    read, write = os.pipe()
    proc = subprocess.Popen([exe, "-displayfd", str(write), "-screen", "0", "1024x768x24",
                             "-nolisten", "tcp"], pass_fds=(write,),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(write)
    with os.fdopen(read) as f:
        number = f.readline().strip()  # written once the server accepts connections
    if not number:
        proc.kill()
        pytest.skip("Xvfb did not start")
    yield f":{number}"
    proc.terminate()
    proc.wait(timeout=10)
