"""Shared fixtures: one headless GL context per session and an offscreen renderer on it.

GL tests are skipped (not failed) when no OpenGL context can be made; CI installs Mesa so
they run there. Each GL test checks that it left no GL error behind. Renderers make their own
context current whenever they work (engine/render/offscreen.py), so no test re-selects one.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from paths import SCENES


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
    """render(scene, exports=(), **configure) -> RenderResult, on the shared renderer."""
    from kurv.effects import pipeline
    from kurv.engine.scene.scene_file import SceneFile

    def _render(scene, exports=(), **kwargs):
        if not isinstance(scene, SceneFile):
            path = Path(scene)
            scene = SceneFile.load(path if path.is_absolute() else SCENES / path, pipeline())
        offscreen.configure(scene, **kwargs)
        return offscreen.render(exports)

    return _render
