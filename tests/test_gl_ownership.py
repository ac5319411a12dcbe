"""Every GL object has one owner that frees it: a long run of frames that switch effect, view and
size leaves no objects behind, and closing a renderer frees everything it made."""

from __future__ import annotations

import itertools

import pytest
from gl_objects import count_gl_objects
from paths import SCENES

from kurv.effects import ao_effect_names, default_config, pipeline
from kurv.effects.composite import view_names
from kurv.engine.params import Override
from kurv.engine.render.context import create_headless_context
from kurv.engine.render.offscreen import OffscreenRenderer
from kurv.engine.scene.scene_file import SceneFile

pytestmark = pytest.mark.gl


def _frames():
    """One period of switching: every AO effect (blur on and off), every view, two sizes."""
    effects = ao_effect_names()
    views = view_names()
    sizes = ((64, 48), (80, 40))
    return [(effect, views[i % len(views)], sizes[i % 2], i % 3 == 0)
            for i, effect in enumerate(itertools.islice(itertools.cycle(effects), 2 * len(views)))]


def _render(renderer, scene, frame):
    effect, view, size, blur = frame
    overrides = [Override(effect, "blur", blur)]
    stage = renderer.stage(scene, effect=effect, view=view, size=size, overrides=overrides)
    renderer.render(stage, ("ao", "depth"))


def test_two_hundred_frames_switching_everything_accumulate_no_gl_objects():
    ctx = create_headless_context()
    try:
        scene = SceneFile.load(SCENES / "box_corner.toml", default_config())
        period = _frames()
        with OffscreenRenderer(pipeline(), ctx) as renderer:
            for frame in period * 2:  # compile every variant, fill the pool
                _render(renderer, scene, frame)
            before = count_gl_objects(ctx)
            pool = renderer.renderer.pool.texture_count
            rounds = -(-200 // len(period))
            for frame in period * rounds:
                _render(renderer, scene, frame)
            after = count_gl_objects(ctx)
            assert rounds * len(period) >= 200
            assert after == before
            assert renderer.renderer.pool.texture_count == pool
            assert before["texture"] > 5 and before["program"] > 5  # the count sees them
        ctx.__enter__()
        assert count_gl_objects(ctx) == {kind: 0 for kind in before}  # all freed on close
    finally:
        ctx.release()
