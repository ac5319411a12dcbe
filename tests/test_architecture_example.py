"""docs/architecture.md's "Writing an effect" example, rendered exactly as the page prints it:
its module and its shader are taken from the page, registered in a pipeline of their own, and the
effect must behave as AO (an open plane stays open, a box corner occludes towards its crease)."""

from __future__ import annotations

import re
import shutil
import sys
import types

import numpy as np
import pytest
from paths import REPO, SCENES

from kurv.effects import make_pipeline, registry
from kurv.engine.config import FrameConfig
from kurv.engine.params import Override
from kurv.engine.render import shaders
from kurv.engine.render.offscreen import OffscreenRenderer
from kurv.engine.scene.scene_file import SceneFile

pytestmark = pytest.mark.gl


def _blocks(language: str) -> list[str]:
    text = (REPO / "docs" / "architecture.md").read_text()
    return re.findall(rf"```{language}\n(.*?)```", text, re.S)


@pytest.fixture
def example(tmp_path, monkeypatch):
    """A renderer whose pipeline has the page's effect, with its shader beside kurv's own."""
    (python,) = _blocks("python")
    (glsl,) = _blocks("glsl")
    module = types.ModuleType("neighbour_ao")
    monkeypatch.setitem(sys.modules, module.__name__, module)  # dataclasses look it up
    exec(compile(python, "docs/architecture.md", "exec"), module.__dict__)  # noqa: S102
    folder = tmp_path / "shaders"
    shutil.copytree(shaders.shader_dir(), folder)
    (folder / "neighbour_ao.frag").write_text(glsl)
    monkeypatch.setattr(shaders, "shader_dir", lambda: folder)
    ours = make_pipeline({**registry(), "neighbour_ao": module.NeighbourAO})
    with OffscreenRenderer(ours) as renderer:
        yield renderer, ours


def test_the_documented_effect_renders_as_ao(example):
    renderer, ours = example
    plane = SceneFile.load(SCENES / "plane.toml", FrameConfig.defaults(ours))
    stage = renderer.stage(plane, effect="neighbour_ao", size=(96, 72))
    ao = renderer.render(stage, ("ao",)).arrays["ao"]
    assert (renderer.render(stage, ("depth",)).arrays["depth"] > 0).mean() > 0.5
    assert np.abs(ao).max() < 1e-3  # neighbours lie in the tangent plane: open
    corner = SceneFile.load(SCENES / "box_corner.toml", FrameConfig.defaults(ours))
    radius = Override("neighbour_ao", "radius", 1.0)
    stage = renderer.stage(corner, effect="neighbour_ao", size=(96, 72), overrides=[radius])
    ao = renderer.render(stage, ("ao",)).arrays["ao"]
    assert ao.max() > 0.1  # the walls occlude the floor near the creases
    stage = renderer.stage(corner, effect="neighbour_ao", size=(96, 72),
                           overrides=[radius, Override("neighbour_ao", "taps", 4)])
    fewer = renderer.render(stage, ("ao",)).arrays["ao"]
    assert not np.array_equal(fewer, ao)  # the define parameter picked another variant


def test_the_documented_effect_is_in_the_default_lists(example, monkeypatch):
    # `kurv profile` and `kurv compare` with no --effects list it too: no other edit.
    import kurv.effects
    from kurv.tools.variants import COMPARE_EFFECTS, PROFILE_EFFECTS, variants_or_defaults

    _, ours = example
    monkeypatch.setattr(kurv.effects, "registry", lambda: dict(ours.effects))
    for defaults in (COMPARE_EFFECTS, PROFILE_EFFECTS):
        names = [v.name for v in variants_or_defaults(None, defaults)]
        assert names == [*defaults, "neighbour_ao"]
