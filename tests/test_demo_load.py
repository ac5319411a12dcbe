"""The demo's Load and Reload with broken files (issue 16, item 7): the error is shown in the
panel's one line, and the scene shown before stays, on the GPU too, frame for frame.

The session is driven directly on the tests' headless context (no window): it is what the
panel's Load and Reload buttons call.
"""

from __future__ import annotations

import numpy as np
import pytest
from hostile_files import broken_models
from paths import SCENES

from kurv.engine.render.resources import release_framebuffer
from kurv.tools.demo.options import DemoOptions
from kurv.tools.demo.session import DemoSession

SIZE = (48, 36)


@pytest.fixture
def session(gl_context):
    s = DemoSession(gl_context, DemoOptions(scene=SCENES / "box_corner.toml", size=SIZE))
    texture = gl_context.texture(SIZE, 4)
    fbo = gl_context.framebuffer(color_attachments=[texture])

    def frame() -> np.ndarray:
        s.render(fbo, SIZE)
        return np.frombuffer(texture.read(), np.uint8).reshape(SIZE[1], SIZE[0], 4).copy()

    s.frame = frame
    yield s
    release_framebuffer(gl_context, fbo)  # binds the default one first (a GL pitfall)
    texture.release()
    s.offscreen.close()


def _broken_scenes(folder):
    """Scene files that fail only after their model has loaded, or before it is read."""
    scenes = {}
    texts = {
        "degenerate camera": "model = 'unit.obj'\n[camera]\neye = [1, 1, 1]\ntarget = [1, 1, 1]\n",
        "unknown effect": "model = 'unit.obj'\neffect = 'nope'\n",
        "archive as model": "model = 'model.zip'\n",
        "TOML syntax": "model = \n",
        "unknown clip": f"model = '{SCENES / 'assets'}/cesium-man/CesiumMan.glb'\n"
                        "[animation]\nclip = 'no such clip'\n",
    }
    (folder / "unit.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    for what, text in texts.items():
        path = folder / f"{what.replace(' ', '_')}.toml"
        path.write_text(text)
        scenes[what] = path
    return scenes


def _shown(s):
    return (s.scene, s.model, s.renderer.scene, s.orbit, s.config)


def test_loading_each_broken_model_keeps_the_scene(session, tmp_path):
    before, image = _shown(session), session.frame()
    assert image[..., :3].std() > 1  # the box corner is drawn, not a blank frame
    files = {**broken_models(tmp_path), **_broken_scenes(tmp_path)}
    for what, path in files.items():
        assert session.load(path) is False, what
        error = session.error
        named = "CesiumMan.glb" if what == "unknown clip" else path.name  # the model's fault
        assert error and "\n" not in error and named in error, (what, error)
        assert "internal error" not in error, (what, error)  # each one is a known refusal
        assert all(a is b for a, b in zip(_shown(session), before, strict=True)), what
        assert np.array_equal(session.frame(), image), what  # the same frame, pixel for pixel


def test_reload_of_a_file_broken_since_keeps_the_scene(session, tmp_path):
    path = tmp_path / "scene.toml"
    (tmp_path / "unit.obj").write_text("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n")
    path.write_text("model = 'unit.obj'\n")
    assert session.load(path) and session.error is None
    before, image = _shown(session), session.frame()
    (tmp_path / "unit.obj").write_text("v 0 0 0\nv 1 0 0\nf 1 2 9\n")  # now broken
    assert session.reload() is False and "unit.obj" in session.error
    assert all(a is b for a, b in zip(_shown(session), before, strict=True))
    assert np.array_equal(session.frame(), image)
    path.write_text("model = 'unit.obj'\nsize = [0, 0]\n")  # the scene file itself
    assert session.reload() is False and "scene.toml" in session.error


def test_a_bug_while_loading_is_shown_and_the_window_stays(session, monkeypatch):
    # A bug (an exception kurv does not expect) is simulated inside the model loader.
    from kurv.engine.render import offscreen

    def broken(path, *args, **kwargs):
        raise IndexError("index 4294967295 is out of bounds")

    monkeypatch.setattr(offscreen, "load_model", broken)
    monkeypatch.setattr(session.offscreen, "_models", {})  # nothing cached: the loader runs
    before, image = _shown(session), session.frame()
    assert session.load(SCENES / "plane.toml") is False
    assert "internal error (IndexError: index 4294967295" in session.error
    assert "plane.toml" in session.error and "\n" not in session.error
    assert all(a is b for a, b in zip(_shown(session), before, strict=True))
    assert np.array_equal(session.frame(), image)


def test_a_good_file_still_loads_after_the_broken_ones(session, tmp_path):
    for path in broken_models(tmp_path).values():
        session.load(path)
    assert session.load(SCENES / "plane.toml") and session.error is None
    assert session.scene.source.name == "plane.toml"
