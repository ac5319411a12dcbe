"""Shared fixtures: one headless GL context per session and an offscreen renderer on it.

GL tests are skipped (not failed) when no OpenGL context can be made; CI installs Mesa so
they run there. Each GL test checks that it left no GL error behind.
"""

from __future__ import annotations

from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
SCENES = REPO / "scenes"
SHARED_ASSETS = REPO.parent / "shared" / "assets"


@pytest.fixture(scope="session")
def gl_context():
    """The session's headless moderngl context (EGL)."""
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
    """An OffscreenRenderer on the session context (shared model cache)."""
    from kurv.engine.render.offscreen import OffscreenRenderer

    with gl_context:  # its GL objects must be made in this context, whichever is current
        return OffscreenRenderer(gl_context)


@pytest.fixture(autouse=True)
def _session_context_is_current(request):
    """Make the session context current for every test that uses it: a `kurv` command run
    in-process creates and leaves its own context current."""
    if "gl_context" not in request.fixturenames:
        yield
        return
    with request.getfixturevalue("gl_context"):
        yield


@pytest.fixture
def gl(gl_context):
    """The context, with a check that the test leaves no GL error."""
    gl_context.error  # clear anything left over  # noqa: B018
    yield gl_context
    assert gl_context.error == "GL_NO_ERROR"


@pytest.fixture
def render(offscreen, gl):
    """render(scene, exports=(), **configure) -> RenderResult, on the shared renderer."""
    from kurv.engine.scene.scene_file import SceneFile

    def _render(scene, exports=(), **kwargs):
        if not isinstance(scene, SceneFile):
            path = Path(scene)
            scene = SceneFile.load(path if path.is_absolute() else SCENES / path)
        offscreen.configure(scene, **kwargs)
        return offscreen.render(exports)

    return _render


def shared_asset(relative: str) -> Path:
    """A model from ../shared/assets; skips the test when the folder is not there."""
    path = SHARED_ASSETS / relative
    if not path.exists():
        pytest.skip(f"shared asset not available: {path}")
    return path
