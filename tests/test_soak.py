"""Soak (issue 15 item 5): 2,000 frames switching effect, view, parameters and size every few
frames leak nothing: GL objects, resident memory and the texture pool stay bounded.

Headless through the OffscreenRenderer, and in the demo's own window under Xvfb (tests/soak.py
run as a script). Bounded means: no GL object is ever dropped without a release; after the
warm-up (a sweep through every shader variant the switching reaches, then 200 random frames)
no new program, and the live GL objects in the second half at most the pool's bound above
what the first half reached; the pool
never holds more than twice the largest frame's textures (`soak.pool_bound`); resident memory
grows by less than `RSS_SLACK_MIB` over the second half.
Marked slow (CI runs them).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from paths import REPO, SCENES
from soak import Switcher, Usage, pool_bound

FRAMES = 2000
SEEDS = (11, 20260101)  # the second was not used while writing the test
RSS_SLACK_MIB = 48  # allocator noise over 800 frames; a leak of one texture a switch is more


def _assert_bounded(usage: Usage, pool_limit: int, warm_up: int) -> None:
    middle = warm_up + (FRAMES - warm_up) // 2
    frames = usage.column(0)
    assert np.count_nonzero(frames >= warm_up) >= 8, (warm_up, usage.samples)
    after, second = frames >= warm_up, frames >= middle
    objects, leaked = usage.column(1), usage.column(2)
    rss, textures, pool_bytes, programs = (usage.column(i) for i in (3, 4, 5, 6))
    assert leaked.max() == 0, usage.samples  # nothing dropped without a release
    # Every program exists once the variant sweep is done; after it, the other GL objects
    # move only with the pool's textures and their framebuffers, while a leak would add some
    # with every switch (hundreds over the second half).
    assert programs[after].max() == programs[after].min(), usage.samples
    assert objects[after].max() - objects[after].min() <= 2 * pool_limit, usage.samples
    assert objects[second].max() <= objects[after & ~second].max() + pool_limit, usage.samples
    assert textures.max() <= pool_limit, (pool_limit, usage.samples)
    assert pool_bytes.max() < 64 << 20, usage.samples  # a few frames' worth at <= 128x96
    assert rss[second].max() - rss[second].min() < RSS_SLACK_MIB, usage.samples


@pytest.mark.slow
@pytest.mark.parametrize("seed", SEEDS)
def test_two_thousand_headless_frames_stay_bounded(gl_context, seed):
    from kurv.effects import default_config, pipeline
    from kurv.engine.render.offscreen import OffscreenRenderer
    from kurv.engine.scene.scene_file import SceneFile
    from kurv.tools.options import parse_override

    mode = gl_context.gc_mode
    gl_context.gc_mode = "context_gc"  # a wrapper dropped unreleased is queued, not leaked
    try:
        with OffscreenRenderer(pipeline(), gl_context) as renderer:
            scene = SceneFile.load(SCENES / "box_corner.toml", default_config())
            switcher, usage = Switcher(pipeline(), seed), Usage()
            for frame in range(FRAMES):
                step = switcher.next(frame)
                if step is not None:
                    effect, view, overrides, size = step
                    stage = renderer.stage(scene, effect=effect, view=view, size=size,
                                           overrides=[parse_override(t) for t in overrides])
                renderer.render(stage)
                if frame % 50 == 49:
                    usage.sample(frame + 1, gl_context, renderer.renderer.pool)
            limit = pool_bound(renderer, stage.config, stage.camera, pipeline())
        _assert_bounded(usage, limit, switcher.warm_up)
    finally:
        gl_context.objects.clear()
        gl_context.gc_mode = mode


@pytest.mark.slow
def test_two_thousand_demo_frames_under_xvfb_stay_bounded(xvfb):
    env = {**os.environ, "DISPLAY": xvfb}
    env.pop("MODERNGL_WINDOW", None)
    run = subprocess.run([sys.executable, str(REPO / "tests" / "soak.py"),
                          str(SCENES / "box_corner.toml"), str(FRAMES), str(SEEDS[1])],
                         cwd=REPO, env=env, capture_output=True, text=True, timeout=900)
    assert run.returncode == 0, run.stderr[-3000:]
    result = json.loads(run.stdout.strip().splitlines()[-1])
    _assert_bounded(Usage([tuple(s) for s in result["samples"]]), result["pool_bound"],
                    result["warm_up"])
